//! `_design_grid`: the linkages of a grid of design-file parameters (`linkage_rs.sweep.design_grid`). Each path is
//! parsed once by linkage-opt's parser ([`FileParam`]), each value checked against its path once, and each
//! combination built from the base's design file with the typed set: no dict is patched, no text is written.

use linkage_core::DesignFile;
use linkage_opt::param::{FileParam, ParamValue};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyMapping, PyString};

use crate::convert::type_name;
use crate::design::{PyDesign, PyLinkage};
use crate::errors::{to_py, LinkageError};

fn shown(obj: &Bound<'_, PyAny>) -> String {
    obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| type_name(obj))
}

/// The design file of a `Linkage` (the file it was read from, or its own), a `Design` (the paper's file of it)
/// or a dict with the design file's keys.
fn base_file(base: &Bound<'_, PyAny>) -> PyResult<DesignFile> {
    if let Ok(d) = base.cast::<PyDesign>() {
        return DesignFile::from_paper(&d.get().design, None).map_err(to_py);
    }
    if let Ok(l) = base.cast::<PyLinkage>() {
        return Ok(l.get().file());
    }
    if base.is_instance_of::<PyDict>() {
        return crate::convert::design_file_of(base);
    }
    if let Ok(m) = base.cast::<PyMapping>() {
        let d = PyDict::new(base.py());
        d.update(m)?;
        return crate::convert::design_file_of(d.as_any());
    }
    Err(PyTypeError::new_err(format!(
        "base must be a Linkage, a Design or a design-file dict, got {}",
        type_name(base)
    )))
}

/// One value of `path`: a string (a word, `"none"`), a sequence of real numbers (a list, tuple or numpy array),
/// or a real number (numpy scalars included); a `TypeError` naming the path and the value otherwise.
fn value_of(path: &str, obj: &Bound<'_, PyAny>) -> PyResult<ParamValue> {
    let bad = || {
        PyTypeError::new_err(format!(
            "params[{path:?}]: a value must be a number, a sequence of numbers or a word such as \"none\" (got {})",
            shown(obj)
        ))
    };
    let number = |x: &Bound<'_, PyAny>| {
        let refused = x.is_instance_of::<PyString>() || x.is_instance_of::<PyBytes>() || x.is_instance_of::<PyBool>();
        if refused {
            return Err(bad());
        }
        x.extract::<f64>().map_err(|_| bad())
    };
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(ParamValue::Word(s.to_str()?.to_string()));
    }
    if obj.is_instance_of::<PyDict>() || obj.is_instance_of::<PyBytes>() {
        return Err(bad());
    }
    // A sized object is a sequence; a 0-d numpy array has no length and is a number.
    if obj.len().is_ok() {
        let numbers: PyResult<Vec<f64>> = obj.try_iter().map_err(|_| bad())?.map(|x| number(&x?)).collect();
        return numbers.map(ParamValue::Numbers);
    }
    number(obj).map(ParamValue::Number)
}

/// Every combination of `params`' values applied to `base`, as linkages, in `itertools.product` order.
#[pyfunction]
#[pyo3(name = "_design_grid")]
pub fn design_grid(py: Python<'_>, base: &Bound<'_, PyAny>, params: &Bound<'_, PyAny>) -> PyResult<Vec<PyLinkage>> {
    let base = base_file(base)?;
    let Ok(params) = params.cast::<PyMapping>() else {
        return Err(PyTypeError::new_err(format!(
            "params must be a dict of parameter path -> values, got {}",
            type_name(params)
        )));
    };
    let items: Vec<(Bound<'_, PyAny>, Bound<'_, PyAny>)> = params.items()?.extract()?;
    // The paths first, each parsed once; two naming one place are refused.
    let mut paths: Vec<(String, FileParam)> = Vec::with_capacity(items.len());
    for (key, _) in &items {
        let Ok(text) = key.cast::<PyString>() else {
            return Err(PyTypeError::new_err(format!(
                "parameter path must be a str, got {}: {}",
                type_name(key),
                shown(key)
            )));
        };
        let text = text.to_str()?.to_string();
        let param = FileParam::parse(&text).map_err(to_py)?;
        if let Some((other, _)) = paths.iter().find(|(_, q)| q.alternatives(param)) {
            return Err(PyValueError::new_err(format!(
                "parameter paths '{other}' and '{text}' both give the grid's spacing (a step or counts): give one"
            )));
        }
        if let Some((other, q)) = paths.iter().find(|(_, q)| q.overlaps(param)) {
            return Err(PyValueError::new_err(if *q == param {
                format!("parameter paths '{other}' and '{text}' name the same value")
            } else if param.value_len() < q.value_len() {
                format!("parameter path '{text}' lies inside '{other}'")
            } else {
                format!("parameter path '{other}' lies inside '{text}'")
            }));
        }
        paths.push((text, param));
    }
    let mut values: Vec<Vec<ParamValue>> = Vec::with_capacity(items.len());
    for ((text, param), (_, given)) in paths.iter().zip(&items) {
        let not_values =
            || PyTypeError::new_err(format!("params[{text:?}] must be a sequence of values, got {}", type_name(given)));
        if given.is_instance_of::<PyString>() || given.is_instance_of::<PyBytes>() {
            return Err(not_values());
        }
        let mut list = Vec::new();
        for v in given.try_iter().map_err(|_| not_values())? {
            let v = value_of(text, &v?)?;
            param.check(&v).map_err(to_py)?;
            list.push(v);
        }
        values.push(list);
    }

    let lens: Vec<usize> = values.iter().map(Vec::len).collect();
    let total = lens.iter().try_fold(1usize, |n, &k| n.checked_mul(k)).ok_or_else(|| {
        PyValueError::new_err(format!("the grid has more designs than fit in memory ({lens:?} values)"))
    })?;
    let mut out = Vec::new();
    out.try_reserve_exact(total).map_err(|_| {
        pyo3::exceptions::PyMemoryError::new_err(format!("cannot hold a grid of {total} designs ({lens:?} values)"))
    })?;
    let mut at = vec![0usize; values.len()];
    for index in 0..total {
        // The combination `index`, the last path varying fastest.
        let mut rest = index;
        for (k, &n) in lens.iter().enumerate().rev() {
            at[k] = rest % n;
            rest /= n;
        }
        let mut file = base.clone();
        let built = paths
            .iter()
            .zip(&values)
            .zip(&at)
            .try_for_each(|(((_, p), vs), &i)| p.set(&mut file, &vs[i]))
            .map_err(to_py)
            .and_then(|()| PyLinkage::from_file_struct(&file));
        match built {
            Ok(linkage) => out.push(linkage),
            Err(e) if e.is_instance_of::<LinkageError>(py) => {
                let combination: Vec<String> =
                    paths.iter().zip(&values).zip(&at).map(|(((_, p), vs), &i)| format!("{p}={}", vs[i])).collect();
                let err =
                    LinkageError::new_err(format!("design {index} ({}): {}", combination.join(", "), e.value(py)));
                err.set_cause(py, Some(e));
                return Err(err);
            }
            Err(e) => return Err(e),
        }
        if index % 1024 == 1023 {
            py.check_signals()?;
        }
    }
    Ok(out)
}
