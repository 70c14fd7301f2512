//! At start, after the bundled robots: every record of the store into the cache, then
//! the store attached to the registry so that later changes are written to it.

use crate::error::Result;
use crate::registry::Registry;
use crate::store::ModelStore;

/// What [`restore`] did.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Restored {
    /// Names loaded from the store.
    pub loaded: Vec<String>,
    /// `(origin, why)` of every record skipped (each also logged as a warning).
    pub skipped: Vec<(String, String)>,
}

/// Loads every record of `store` into `registry` (as uploaded, not bundled models) and
/// attaches the store to it. A record that cannot be read, no longer parses, names a
/// bundled robot or does not fit the cache's limits is reported and skipped, never
/// fatal; a record whose document now gives another content id is loaded under the
/// new id, reported, and its record rewritten with the new id. Only a store that cannot be read at all is an error.
///
/// Call it before serving: records are loaded without being written back, because the
/// store is attached only at the end.
pub fn restore(registry: &Registry, store: Box<dyn ModelStore>) -> Result<Restored> {
    let loaded = store.load()?;
    let mut out = Restored::default();
    let mut skip = |origin: String, why: String| {
        tracing::warn!(record = %origin, store = %store.describe(), "model store: skipped: {why}");
        out.skipped.push((origin, why));
    };
    for (origin, why) in loaded.problems {
        skip(origin, why);
    }
    let mut names = Vec::new();
    for (origin, m) in loaded.models {
        if let Ok(e) = registry.get(&m.name) {
            let why = if e.bundled {
                format!(
                    "`{}` is a bundled robot now (id {}); the stored model (id {}) is not \
                     loaded: upload it under another name",
                    m.name, e.id, m.id
                )
            } else {
                format!("`{}` is stored twice", m.name)
            };
            skip(origin, why);
            continue;
        }
        match registry.upload_with(
            &m.name,
            m.format,
            &m.document,
            m.srdf.as_deref().map(|text| crate::registry::Srdf {
                text,
                lenient: m.srdf_lenient,
            }),
            &crate::model::LoadOptions {
                floating_base: m.floating_base,
            },
            false,
            false,
        ) {
            Ok((e, _)) => {
                if e.id != m.id {
                    tracing::warn!(
                        record = %origin, stored_id = %m.id, id = %e.id,
                        "model store: `{}` now has another content id than when it was \
                         uploaded (this version reads its document differently); \
                         serving it under the new id, and recording it",
                        m.name
                    );
                    // The record says what the cache holds (a failure leaves the old id
                    // there: reported again at the next start, nothing lost).
                    let renewed = crate::store::StoredModel {
                        id: e.id.clone(),
                        ..m.clone()
                    };
                    if let Err(err) = store.put(&renewed) {
                        tracing::warn!(record = %origin, "model store: cannot record the new id: {err}");
                    }
                }
                names.push(m.name);
            }
            Err(e) => skip(
                origin,
                format!("`{}` (id {}) does not load: {e}", m.name, m.id),
            ),
        }
    }
    tracing::info!(
        store = %store.describe(),
        robots = ?names,
        skipped = out.skipped.len(),
        "loaded {} uploaded robots from the model store",
        names.len()
    );
    out.loaded = names;
    registry.attach_store(store)?;
    Ok(out)
}
