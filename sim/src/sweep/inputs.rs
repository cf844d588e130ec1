//! What a sweep's rows depend on besides its spec text: the files its runs read (the base
//! scenario, every gait file, the parameter file). Their bytes go into the spec's hash, so a
//! resumed sweep reruns the shards written before one of them changed.

use super::spec::{Field, SweepSpec, Value, Values};
use std::path::PathBuf;

/// The files the runs of `spec` read, as the runs open them, each once, in a fixed order.
pub fn files(spec: &SweepSpec) -> Vec<PathBuf> {
    let mut files = vec![spec.base_path.clone()];
    files.extend(spec.base.gait.clone());
    files.extend(spec.base.params.clone());
    for (i, a) in spec.axes.iter().enumerate() {
        if let (Field::Gait, Values::Names(names)) = (a.field, &a.values) {
            let mut point = spec.point(0);
            for name in names {
                point[i] = Value::Name(name.clone());
                files.extend(spec.scenario(&point).gait);
            }
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    files.retain(|f| seen.insert(f.clone()));
    files
}

/// FNV-1a (64 bits) of the spec's text and of each input file's path and bytes (a file that
/// cannot be read hashes as absent): the hash every shard carries.
pub fn hash(spec: &SweepSpec) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(spec.text.as_bytes());
    for f in files(spec) {
        eat(b"\0");
        eat(f.as_os_str().as_encoded_bytes());
        match std::fs::read(&f) {
            Ok(bytes) => {
                eat(b"\0");
                eat(&(bytes.len() as u64).to_le_bytes());
                eat(&bytes);
            }
            Err(_) => eat(b"\0absent"),
        }
    }
    format!("{h:016x}")
}
