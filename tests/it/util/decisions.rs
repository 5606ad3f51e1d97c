//! Two records of a session that must take the same decisions: every number and word
//! equal, except the EMDs, which may differ by a relative tolerance (issue 25: decisions
//! hold to `DECISION_TOLERANCE`, not to an EMD's last bits).

use serde_json::Value;

/// Keys whose values are EMDs (model errors, the sampling floor, ToM-2's scored values,
/// a statement policy's measured errors): there numbers may differ by the tolerance;
/// everywhere else the records must agree exactly.
pub const EMD_KEYS: [&str; 10] = [
    "model_emd",
    "floor",
    "model_emd_before",
    "model_emd_after",
    "reported_emd_before",
    "reported_emd_after",
    "baseline",
    "scored",
    "model_error",
    "after",
];

/// `a` and `b` agree exactly, except that numbers under an [`EMD_KEYS`] key may differ by
/// `relative` (of the larger); the first difference is reported with its path (`path` names
/// the root).
pub fn agree(a: &Value, b: &Value, path: &str, relative: f64) -> Result<(), String> {
    within(a, b, path, relative, false)
}

fn within(a: &Value, b: &Value, path: &str, relative: f64, emd: bool) -> Result<(), String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) if emd => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() <= relative * x.abs().max(y.abs()) {
                Ok(())
            } else {
                Err(format!("{path}: {x} vs {y}"))
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .try_for_each(|(i, (x, y))| within(x, y, &format!("{path}[{i}]"), relative, emd)),
        (Value::Object(x), Value::Object(y)) if x.len() == y.len() => {
            x.iter().try_for_each(|(k, v)| match y.get(k) {
                Some(w) => within(
                    v,
                    w,
                    &format!("{path}.{k}"),
                    relative,
                    emd || EMD_KEYS.contains(&k.as_str()),
                ),
                None => Err(format!("{path}.{k}: missing")),
            })
        }
        _ if a == b => Ok(()),
        _ => Err(format!("{path}: {a} vs {b}")),
    }
}
