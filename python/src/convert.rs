//! Conversions between Python objects and the JSON and TOML values of the library.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A JSON value as Python objects (dict, list, str, int, float, bool, None).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// JSON text (one of the library's summaries) as Python objects.
pub fn json_text_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

/// A TOML value as Python objects (dict, list, str, int, float, bool; a date as its TOML text).
pub fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    use toml::Value;
    Ok(match v {
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => f.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(toml_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

/// A TOML table as a Python dict.
pub fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, x) in t {
        d.set_item(k, toml_to_py(py, x)?)?;
    }
    Ok(d)
}

/// A Python object as a TOML value: dict (str keys), list or tuple, str, bool, int, float (and the numpy
/// scalars, through `__index__` and `__float__`); `key` names the place for the error message.
pub fn py_to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    use toml::Value;
    if obj.is_instance_of::<PyBool>() || obj.get_type().name()? == "bool_" {
        return Ok(Value::Boolean(obj.is_truthy()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract::<i64>().map(Value::Integer).map_err(|_| {
            pyo3::exceptions::PyOverflowError::new_err(format!(
                "`{key}`: an int beyond the 64 bits of a TOML integer (write it as a float)"
            ))
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(obj.extract::<f64>()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(Value::Table(dict_to_toml(d, key)?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, x) in obj.try_iter()?.enumerate() {
            a.push(py_to_toml(&x?, &format!("{key}[{i}]"))?);
        }
        return Ok(Value::Array(a));
    }
    if obj.hasattr("__index__")? {
        return Ok(Value::Integer(
            obj.call_method0("__index__")?.extract::<i64>()?,
        ));
    }
    if obj.hasattr("__float__")? {
        return Ok(Value::Float(
            obj.call_method0("__float__")?.extract::<f64>()?,
        ));
    }
    if obj.is_none() {
        return Err(PyTypeError::new_err(format!(
            "`{key}`: None has no TOML form (leave the key out for its default)"
        )));
    }
    Err(PyTypeError::new_err(format!(
        "`{key}`: a {} has no TOML form (use a dict, list, str, bool, int or float)",
        obj.get_type().name()?
    )))
}

/// A Python dict as a TOML table (`key` is its place, "" at the top).
pub fn dict_to_toml(d: &Bound<'_, PyDict>, key: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let k: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{}the keys of a scenario are str",
                if key.is_empty() {
                    String::new()
                } else {
                    format!("`{key}`: ")
                }
            ))
        })?;
        let place = if key.is_empty() {
            k.clone()
        } else {
            format!("{key}.{k}")
        };
        t.insert(k, py_to_toml(&v, &place)?);
    }
    Ok(t)
}
