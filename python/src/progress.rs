//! Progress callbacks: a Python callable called with (done, total) at most every 0.1 s (and once at the
//! end), taking the GIL only for the call. An exception raised by the callable is kept, the callable is
//! not called again, and the exception is raised when the run returns (the run itself goes on: the
//! library's runs cannot be stopped half-way).

use pyo3::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The least time between two calls.
pub const INTERVAL: Duration = Duration::from_millis(100);

enum Args {
    Time(f64, f64),
    Runs(usize, usize),
}

/// A throttled Python callback (or none).
pub struct Progress {
    callback: Option<Py<PyAny>>,
    last: Option<Instant>,
    error: Option<PyErr>,
}

impl Progress {
    /// A callback, or none.
    pub fn new(callback: Option<Py<PyAny>>) -> Self {
        Self {
            callback,
            last: None,
            error: None,
        }
    }

    /// Call back with (t, t_end) if `force` or at least [`INTERVAL`] has passed since the last call.
    pub fn report(&mut self, done: f64, total: f64, force: bool) {
        self.call(Args::Time(done, total), force);
    }

    /// Call back with (runs done, runs) if `force` or at least [`INTERVAL`] has passed since the last call.
    pub fn report_runs(&mut self, done: usize, total: usize, force: bool) {
        self.call(Args::Runs(done, total), force);
    }

    fn call(&mut self, args: Args, force: bool) {
        let Some(cb) = &self.callback else { return };
        if self.error.is_some() {
            return;
        }
        if !force && self.last.is_some_and(|t| t.elapsed() < INTERVAL) {
            return;
        }
        self.last = Some(Instant::now());
        let r = Python::attach(|py| match args {
            Args::Time(a, b) => cb.call1(py, (a, b)).map(|_| ()),
            Args::Runs(a, b) => cb.call1(py, (a, b)).map(|_| ()),
        });
        if let Err(e) = r {
            self.error = Some(e);
        }
    }

    /// The callback's exception, if it raised one.
    pub fn finish(self) -> PyResult<()> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// Progress over a number of runs made in parallel (the studies): `done()` from any thread.
pub struct RunCounter {
    total: usize,
    done: AtomicUsize,
    progress: Mutex<Progress>,
}

impl RunCounter {
    /// Count `total` runs, reporting to `callback`.
    pub fn new(callback: Option<Py<PyAny>>, total: usize) -> Self {
        Self {
            total,
            done: AtomicUsize::new(0),
            progress: Mutex::new(Progress::new(callback)),
        }
    }

    /// One run is done.
    pub fn done(&self) {
        let k = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if let Ok(mut p) = self.progress.lock() {
            p.report_runs(k, self.total, k == self.total);
        }
    }

    /// The callback's exception, if it raised one.
    pub fn finish(self) -> PyResult<()> {
        match self.progress.into_inner() {
            Ok(p) => p.finish(),
            Err(_) => Ok(()),
        }
    }
}
