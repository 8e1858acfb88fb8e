//! Writing output files so that a reader never sees a half-written file and a failing command leaves
//! nothing behind: each file is written to a temporary name unique to this process and this write
//! (`.<name>.<pid>-<counter>.tmp`) in the same folder, synced, and renamed over the target. Two
//! processes writing the same path cannot share a temporary file; the last rename wins, whole.
//!
//! [`FileSet`] stages several files and publishes them together: all are written to their temporary
//! names first, and only when every one of them is complete are they renamed, so an error in one
//! leaves none of them (a failure of the rename step itself, which does not happen on one local file
//! system short of a crash, is reported, and the temporaries are removed).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A temporary path next to `path`, unique to this process and call, keeping `path`'s extension last
/// (plotters' bitmap backend chooses its encoder by extension): `.<name>.<pid>-<n>.tmp.<ext>`.
pub fn temporary_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = folder_of(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    dir.join(format!(
        ".{name}.{}-{}.tmp{ext}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Remove the temporary files that earlier writes of `path` left behind when their process was killed
/// (a name `.<name>.<pid>-<n>.tmp*` whose process no longer runs). Linux only (it asks `/proc`); elsewhere
/// nothing is removed. Errors are ignored: this is housekeeping.
pub fn remove_stale_temporaries(path: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    let prefix = format!(".{name}.");
    let Ok(entries) = std::fs::read_dir(folder_of(path)) else {
        return;
    };
    for e in entries.flatten() {
        let f = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = f.strip_prefix(&prefix) else {
            continue;
        };
        let Some((pid, tail)) = rest.split_once('-') else {
            continue;
        };
        let is_tmp = tail
            .split_once('.')
            .is_some_and(|(n, ext)| n.parse::<u64>().is_ok() && ext.starts_with("tmp"));
        if let (Ok(pid), true) = (pid.parse::<u32>(), is_tmp) {
            if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// The folder of `path` ("." when it has none).
pub fn folder_of(path: &Path) -> PathBuf {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// An I/O error with the path it concerns.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    /// The file (or folder).
    pub path: PathBuf,
    /// The reason.
    #[source]
    pub source: std::io::Error,
}

fn werr(path: &Path) -> impl Fn(std::io::Error) -> WriteError + '_ {
    move |source| WriteError {
        path: path.to_path_buf(),
        source,
    }
}

fn write_temp(tmp: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = std::fs::File::create(tmp)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Write `bytes` to `path` atomically (module documentation). Creates the folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let dir = folder_of(path);
    std::fs::create_dir_all(&dir).map_err(werr(&dir))?;
    remove_stale_temporaries(path);
    let tmp = temporary_path(path);
    let res = write_temp(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res.map_err(werr(path))
}

/// Files staged to be published together (module documentation). Dropping an unpublished set removes
/// its temporary files.
#[derive(Debug, Default)]
pub struct FileSet {
    staged: Vec<(PathBuf, PathBuf)>,
}

impl FileSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Write `bytes` to a temporary file for `path` (creating the folder).
    pub fn add(&mut self, path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
        let dir = folder_of(path);
        std::fs::create_dir_all(&dir).map_err(werr(&dir))?;
        remove_stale_temporaries(path);
        let tmp = temporary_path(path);
        if let Err(e) = write_temp(&tmp, bytes) {
            let _ = std::fs::remove_file(&tmp);
            return Err(werr(path)(e));
        }
        self.staged.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// Stage a file written by `write` at a temporary path it is given (for writers that only write to
    /// paths, such as the PNG renderer). The temporary path keeps `path`'s extension.
    pub fn add_with<E>(
        &mut self,
        path: &Path,
        write: impl FnOnce(&Path) -> Result<(), E>,
    ) -> Result<(), E>
    where
        E: From<WriteError>,
    {
        let dir = folder_of(path);
        std::fs::create_dir_all(&dir).map_err(werr(&dir))?;
        remove_stale_temporaries(path);
        let tmp = temporary_path(path);
        match write(&tmp) {
            Ok(()) => {
                self.staged.push((tmp, path.to_path_buf()));
                Ok(())
            }
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e)
            }
        }
    }

    /// Stage a file written through a buffered writer (for output too large to build in memory first).
    pub fn add_stream<E>(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> Result<(), E>,
    ) -> Result<(), E>
    where
        E: From<WriteError>,
    {
        self.add_with(path, |tmp| {
            let f = std::fs::File::create(tmp).map_err(werr(path))?;
            let mut w = std::io::BufWriter::new(f);
            write(&mut w)?;
            let f = w.into_inner().map_err(|e| werr(path)(e.into_error()))?;
            f.sync_all().map_err(werr(path))?;
            Ok(())
        })
    }

    /// The target paths, in the order they were added.
    pub fn paths(&self) -> Vec<PathBuf> {
        self.staged.iter().map(|(_, p)| p.clone()).collect()
    }

    /// Rename every staged file over its target. Returns the targets.
    pub fn publish(mut self) -> Result<Vec<PathBuf>, WriteError> {
        let staged = std::mem::take(&mut self.staged);
        let mut done = Vec::with_capacity(staged.len());
        let mut iter = staged.into_iter();
        while let Some((tmp, path)) = iter.next() {
            if let Err(e) = std::fs::rename(&tmp, &path) {
                let _ = std::fs::remove_file(&tmp);
                for (t, _) in iter {
                    let _ = std::fs::remove_file(&t);
                }
                return Err(werr(&path)(e));
            }
            done.push(path);
        }
        Ok(done)
    }
}

impl Drop for FileSet {
    fn drop(&mut self) {
        for (tmp, _) in &self.staged {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_differ_between_calls_and_keep_the_extension() {
        let p = Path::new("out/x/fig.png");
        let (a, b) = (temporary_path(p), temporary_path(p));
        assert_ne!(a, b);
        assert_eq!(a.extension().unwrap(), "png");
        assert_eq!(a.parent().unwrap(), Path::new("out/x"));
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let dir = std::env::temp_dir().join(format!("td-io-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        // pid 4294967295 does not run; our own pid does
        let dead = dir.join(".a.csv.4294967295-3.tmp");
        let ours = dir.join(format!(".a.csv.{}-9.tmp", std::process::id()));
        let other = dir.join(".b.csv.4294967295-3.tmp");
        for f in [&dead, &ours, &other] {
            std::fs::write(f, b"x").unwrap();
        }
        write_atomic(&dir.join("a.csv"), b"1\n").unwrap();
        if Path::new("/proc/self").exists() {
            assert!(!dead.exists());
        }
        assert!(ours.exists() && other.exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_dropped_file_set_leaves_nothing() {
        let dir = std::env::temp_dir().join(format!("td-io-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        {
            let mut set = FileSet::new();
            set.add(&dir.join("a.csv"), b"1\n").unwrap();
            set.add(&dir.join("b.csv"), b"2\n").unwrap();
        }
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        let mut set = FileSet::new();
        set.add(&dir.join("a.csv"), b"1\n").unwrap();
        assert_eq!(set.publish().unwrap(), vec![dir.join("a.csv")]);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
