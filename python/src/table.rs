//! A table of results: the CSV text the command line writes, and its columns as numpy arrays.
//!
//! The arrays are parsed from that very text (Rust's correctly rounded `str::parse::<f64>`), so they hold
//! exactly the numbers the command line prints (`{:.12e}`, 13 significant digits, in the runs; `{:.9e}` in
//! the studies), and `numpy.loadtxt` of the command line's file gives the same array bit for bit. They
//! are not the unrounded f64 of the computation: the CSV is the reference the Python results equal.

use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PySlice};
use std::borrow::Cow;

/// Columns that hold words (the law's or mechanism's mode, an error message, a tuning outcome, a study
/// case, the modes of a switch); any other column whose cells are not all numbers is text too.
const TEXT_COLUMNS: [&str; 7] = ["mode", "error", "end", "feasible", "case", "from", "to"];

/// A parsed CSV text (built without the GIL).
#[derive(Debug, Clone)]
pub struct Csv {
    /// The text itself.
    pub text: String,
    /// The `#` lines before the header, without the `# `.
    pub comment: Option<String>,
    /// Header names (with units).
    pub columns: Vec<String>,
    /// Row-major values; NaN for empty cells and for the cells of text columns.
    pub values: Vec<f64>,
    /// Number of rows.
    pub rows: usize,
    /// The text columns: (index, cells).
    pub text_columns: Vec<(usize, Vec<String>)>,
}

/// The fields of one CSV line; a field in double quotes may hold commas (the library writes no escaped
/// quotes: it replaces `"` by `'` in what it quotes). Slices of the line unless a field is quoted.
fn fields(line: &str) -> Vec<Cow<'_, str>> {
    if !line.contains('"') {
        return line.split(',').map(Cow::Borrowed).collect();
    }
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(Cow::Owned(std::mem::take(&mut cur))),
            c => cur.push(c),
        }
    }
    out.push(Cow::Owned(cur));
    out
}

/// Parse the CSV text of one of the library's writers (each cell is parsed once).
pub fn parse_csv(text: String) -> Result<Csv, String> {
    let mut comment: Vec<&str> = Vec::new();
    let mut lines = text.lines().peekable();
    while let Some(l) = lines.peek() {
        if let Some(c) = l.strip_prefix('#') {
            comment.push(c.strip_prefix(' ').unwrap_or(c));
            lines.next();
        } else {
            break;
        }
    }
    let header = lines.next().ok_or("a CSV text without a header")?;
    let columns: Vec<String> = fields(header).into_iter().map(Cow::into_owned).collect();
    let nc = columns.len();
    let rows: Vec<Vec<Cow<'_, str>>> = lines.filter(|l| !l.is_empty()).map(fields).collect();
    // a column is text if it is one of TEXT_COLUMNS or holds a cell that is not a number
    let mut is_text: Vec<bool> = columns
        .iter()
        .map(|c| TEXT_COLUMNS.contains(&c.as_str()))
        .collect();
    let mut values = Vec::with_capacity(rows.len() * nc);
    for (i, r) in rows.iter().enumerate() {
        if r.len() != nc {
            return Err(format!(
                "row {} has {} fields where the header has {nc}",
                i + 1,
                r.len()
            ));
        }
        for (j, cell) in r.iter().enumerate() {
            values.push(if is_text[j] || cell.is_empty() {
                f64::NAN
            } else {
                cell.parse::<f64>().unwrap_or_else(|_| {
                    is_text[j] = true;
                    f64::NAN
                })
            });
        }
    }
    let text_columns: Vec<(usize, Vec<String>)> = (0..nc)
        .filter(|&j| is_text[j])
        .map(|j| (j, rows.iter().map(|r| r[j].to_string()).collect()))
        .collect();
    // a column found to be text half-way: NaN in its numeric cells too
    for (j, _) in &text_columns {
        for i in 0..rows.len() {
            values[i * nc + j] = f64::NAN;
        }
    }
    let comment = if comment.is_empty() {
        None
    } else {
        Some(comment.join("\n"))
    };
    let n = rows.len();
    drop(rows);
    Ok(Csv {
        text,
        comment,
        columns,
        values,
        rows: n,
        text_columns,
    })
}

/// A table of results: the CSV the command line writes, with its columns as numpy arrays.
///
/// `columns` are the CSV header's names (units in the names: `t_s`, `L_m`, `V_m_per_s`, ...); `data` is
/// a read-only 2-D float64 array with one column per name (NaN in text columns and empty cells);
/// `table["L_m"]` is one column (a read-only view; a list of str for a text column such as `mode`);
/// `to_csv()` is the command line's text, byte for byte.
#[pyclass(frozen, module = "tether_deploy", name = "Table")]
pub struct Table {
    csv: Csv,
    data: Py<PyArray2<f64>>,
}

impl Table {
    /// A table from a parsed CSV (needs the GIL for the array).
    pub fn new(py: Python<'_>, mut csv: Csv) -> PyResult<Self> {
        let nc = csv.columns.len();
        // the values move into the array (`csv.values` is not used again)
        let values = std::mem::take(&mut csv.values);
        let arr = numpy::ndarray::Array2::from_shape_vec((csv.rows, nc), values)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?
            .into_pyarray(py);
        arr.getattr("flags")?.setattr("writeable", false)?;
        Ok(Self {
            csv,
            data: arr.unbind(),
        })
    }

    /// A table from CSV text, as a Python object.
    pub fn from_csv(py: Python<'_>, csv: Csv) -> PyResult<Py<Table>> {
        Py::new(py, Self::new(py, csv)?)
    }

    fn index(&self, name: &str) -> PyResult<usize> {
        self.csv
            .columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| {
                PyKeyError::new_err(format!(
                    "no column `{name}`; the columns are: {}",
                    self.csv.columns.join(", ")
                ))
            })
    }

    fn column<'py>(&self, py: Python<'py>, j: usize) -> PyResult<Bound<'py, PyAny>> {
        if let Some((_, cells)) = self.csv.text_columns.iter().find(|(k, _)| *k == j) {
            return Ok(PyList::new(py, cells)?.into_any());
        }
        self.data.bind(py).as_any().get_item((PySlice::full(py), j))
    }
}

#[pymethods]
impl Table {
    /// The column names, with units, exactly as the CSV header writes them.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.csv.columns.clone()
    }

    /// The values: a read-only float64 array of shape (rows, columns), NaN in text columns.
    #[getter]
    fn data(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.data.clone_ref(py)
    }

    /// The names of the text columns (e.g. `mode`): their cells are `table[name]`, a list of str.
    #[getter]
    fn text_columns(&self) -> Vec<String> {
        self.csv
            .text_columns
            .iter()
            .map(|(j, _)| self.csv.columns[*j].clone())
            .collect()
    }

    /// The CSV's comment line(s) before the header (e.g. the axes of the positions), or None.
    #[getter]
    fn comment(&self) -> Option<String> {
        self.csv.comment.clone()
    }

    /// (rows, columns).
    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.csv.rows, self.csv.columns.len())
    }

    /// The CSV text, byte for byte what the command line writes.
    fn to_csv(&self) -> String {
        self.csv.text.clone()
    }

    /// The column names (as `columns`).
    fn keys(&self) -> Vec<String> {
        self.csv.columns.clone()
    }

    /// A dict of the columns: name -> 1-D float64 array (a list of str for a text column).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (j, c) in self.csv.columns.iter().enumerate() {
            d.set_item(c, self.column(py, j)?)?;
        }
        Ok(d)
    }

    /// A pandas DataFrame of the columns (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas")?;
        let kw = PyDict::new(py);
        kw.set_item("columns", self.csv.columns.clone())?;
        pd.getattr("DataFrame")?
            .call((self.to_dict(py)?,), Some(&kw))
    }

    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let j = self.index(name)?;
        self.column(py, j)
    }

    fn __contains__(&self, name: &str) -> bool {
        self.csv.columns.iter().any(|c| c == name)
    }

    pub fn __len__(&self) -> usize {
        self.csv.rows
    }

    fn __repr__(&self) -> String {
        format!(
            "Table({} rows: {})",
            self.csv.rows,
            self.csv.columns.join(", ")
        )
    }
}

/// Read a CSV file written by the command line (or by `write`) as a [`Table`].
#[pyfunction]
pub fn read_csv(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Py<Table>> {
    let text = std::fs::read_to_string(&path).map_err(|e| {
        pyo3::exceptions::PyOSError::new_err(format!("cannot read {}: {e}", path.display()))
    })?;
    let csv = parse_csv(text)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("{}: {e}", path.display())))?;
    Table::from_csv(py, csv)
}
