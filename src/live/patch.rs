//! A screen sent as what changed since the last one ([`super::protocol::ToClient::Patch`]):
//! a tree over the screen's JSON in which `{"=": v}` sets a value to `v` and any other
//! object patches the object under the same key, key by key; a key left out is unchanged.
//! An object that lost a key is set whole. Generic over the JSON, so a field added to a
//! screen later is patched like the rest.

use serde_json::{Map, Value};

/// The key of a patch node that sets its value.
const SET: &str = "=";

fn set(v: &Value) -> Value {
    let mut m = Map::new();
    m.insert(SET.into(), v.clone());
    Value::Object(m)
}

/// What turns `old` into `new` (`None`: nothing changed).
pub fn diff(old: &Value, new: &Value) -> Option<Value> {
    match (old, new) {
        (Value::Object(o), Value::Object(n)) if o.keys().all(|k| n.contains_key(k)) => {
            let mut out = Map::new();
            for (k, nv) in n {
                let node = match o.get(k) {
                    Some(ov) => diff(ov, nv),
                    None => Some(set(nv)),
                };
                if let Some(node) = node {
                    out.insert(k.clone(), node);
                }
            }
            (!out.is_empty()).then_some(Value::Object(out))
        }
        _ if old == new => None,
        _ => Some(set(new)),
    }
}

/// A patch that does not fit the value it is applied to.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PatchError {
    #[error("a patch node is not an object")]
    NotANode,
    #[error("a patch for an object, on something else")]
    NotAnObject,
    /// Under key `key`.
    #[error("{key}: {inner}")]
    At { key: String, inner: Box<PatchError> },
}

/// Applies `patch` (from [`diff`]) to `old`; an error if it does not fit (a patched key
/// that `old` has no object under).
pub fn apply(old: &mut Value, patch: &Value) -> Result<(), PatchError> {
    let Value::Object(p) = patch else {
        return Err(PatchError::NotANode);
    };
    if let (1, Some(v)) = (p.len(), p.get(SET)) {
        *old = v.clone();
        return Ok(());
    }
    let Value::Object(o) = old else {
        return Err(PatchError::NotAnObject);
    };
    for (k, node) in p {
        let slot = o.entry(k.clone()).or_insert(Value::Null);
        apply(slot, node).map_err(|e| PatchError::At {
            key: k.clone(),
            inner: Box::new(e),
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_patch_holds_only_what_changed_and_rebuilds_the_new_value() {
        let old = json!({"a": 1, "b": {"c": [1, 2], "d": null, "e": "x"}, "f": {"g": 1}});
        let new = json!({"a": 1, "b": {"c": [1, 3], "d": 2.5, "e": "x"}, "f": {}, "h": true});
        let p = diff(&old, &new).unwrap();
        assert_eq!(
            p,
            json!({"b": {"c": {"=": [1, 3]}, "d": {"=": 2.5}}, "f": {"=": {}}, "h": {"=": true}})
        );
        let mut got = old.clone();
        apply(&mut got, &p).unwrap();
        assert_eq!(got, new);
        assert_eq!(diff(&new, &new), None);
        let mut bad = json!(3);
        let e = apply(&mut bad, &json!({"x": {"y": {"=": 1}}})).unwrap_err();
        assert_eq!(e, PatchError::NotAnObject);
        let mut nested = json!({"x": 1});
        let e = apply(&mut nested, &json!({"x": {"y": {"=": 1}}})).unwrap_err();
        assert_eq!(
            e,
            PatchError::At {
                key: "x".into(),
                inner: Box::new(PatchError::NotAnObject)
            }
        );
        assert_eq!(e.to_string(), "x: a patch for an object, on something else");
    }
}
