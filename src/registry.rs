//! The model cache: compiled models addressed by name or by content id.
//!
//! The id is `sha256:` + the SHA-256 of the normalised model (its tree, names and
//! every number, independent of whitespace, comments or attribute order in the
//! source), so uploading the same robot twice gives one id. Requests hold the
//! `Arc` of their entry, so deleting or replacing a model while they compute is safe.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, OnceLock, RwLock};

use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
use crate::model::{LoadOptions, ModelFormat, RobotModel, parse_model_with};
use crate::store::{ModelStore, StoredModel};

/// A cached model.
#[derive(Debug)]
pub struct ModelEntry {
    /// Name the model is cached under.
    pub name: String,
    /// Content id, `sha256:<hex>`.
    pub id: String,
    /// The compiled model.
    pub model: Arc<RobotModel>,
    /// Loaded at start-up from the robots directory (cannot be deleted or replaced).
    pub bundled: bool,
    /// Source format.
    pub format: ModelFormat,
    /// What loading skipped (an SRDF's elements naming what the model lacks, with
    /// `lenient`), for the uploader to read.
    pub warnings: Vec<String>,
}

/// An SRDF given with a model.
#[derive(Debug, Clone, Copy)]
pub struct Srdf<'a> {
    /// The document.
    pub text: &'a str,
    /// Skip (with a warning) the elements that name joints or links the model lacks,
    /// instead of refusing the document.
    pub lenient: bool,
}

/// What an upload did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UploadOutcome {
    /// A new model was cached.
    Created,
    /// The same content was already cached under that name.
    Unchanged,
    /// Different content replaced the model of that name.
    Replaced,
}

/// The cache. Cheap reads (an `RwLock` held only to clone an `Arc`).
#[derive(Debug)]
pub struct Registry {
    models: RwLock<BTreeMap<String, Arc<ModelEntry>>>,
    max_models: usize,
    max_model_bytes: usize,
    /// Where uploads, replacements and deletions are recorded before they are made
    /// (`--model-store`; see [`crate::store`]).
    store: OnceLock<Box<dyn ModelStore>>,
    /// Held across a change's checks, its store write and its change of the cache, so
    /// that the checks still hold when it is made and the store records what the cache
    /// holds.
    changes: Mutex<()>,
}

/// The normalised content hash of a model.
pub(crate) fn content_id(model: &RobotModel) -> String {
    let mut h = Sha256::new();
    let put_str = |h: &mut Sha256, s: &str| {
        h.update((s.len() as u64).to_le_bytes());
        h.update(s.as_bytes());
    };
    let put_f = |h: &mut Sha256, v: f64| h.update(v.to_bits().to_le_bytes());
    put_str(&mut h, &model.name);
    for j in &model.joints {
        put_str(&mut h, &j.name);
        put_str(&mut h, j.jtype.as_str());
        h.update((j.parent.map_or(u64::MAX, |p| p as u64)).to_le_bytes());
        h.update((j.q_index as u64).to_le_bytes());
        h.update((j.v_index as u64).to_le_bytes());
        for v in j.placement.rot.iter().chain(j.placement.pos.iter()) {
            put_f(&mut h, *v);
        }
        for v in [j.multiplier, j.offset, j.mass] {
            put_f(&mut h, v);
        }
        for v in j.first_moment.iter() {
            put_f(&mut h, *v);
        }
    }
    for a in &model.actuated {
        put_str(&mut h, &a.name);
        put_f(&mut h, a.lower);
        put_f(&mut h, a.upper);
    }
    for f in &model.frames {
        put_str(&mut h, &f.name);
        h.update((f.parent.map_or(u64::MAX, |p| p as u64)).to_le_bytes());
        for v in f.placement.rot.iter().chain(f.placement.pos.iter()) {
            put_f(&mut h, *v);
        }
    }
    let sem = &model.semantic;
    for g in &sem.groups {
        put_str(&mut h, &g.name);
        g.joints.iter().for_each(|j| put_str(&mut h, j));
        put_str(&mut h, g.tip.as_deref().unwrap_or(""));
    }
    for st in &sem.states {
        put_str(&mut h, &st.name);
        put_str(&mut h, &st.group);
        st.q.iter().for_each(|v| put_f(&mut h, *v));
    }
    sem.passive.iter().for_each(|j| put_str(&mut h, j));
    format!("sha256:{}", hex::encode(h.finalize()))
}

/// Checks a cache name: 1–128 characters of `[A-Za-z0-9_.-]`, not starting with `sha256:`.
pub(crate) fn check_name(name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.len() <= 128
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(
            "name",
            format!("`{name}` is not a valid robot name (1-128 characters of A-Z a-z 0-9 _ . -)"),
        ))
    }
}

/// Checks, parses and admits a model for the cache (no lock, no change): the expensive
/// part of an upload, also run on the CPU side for models read from a shared store.
#[allow(clippy::too_many_arguments)]
pub(crate) fn prepare(
    max_model_bytes: usize,
    name: &str,
    format: ModelFormat,
    text: &str,
    srdf: Option<Srdf<'_>>,
    options: &LoadOptions,
    bundled: bool,
) -> Result<Arc<ModelEntry>> {
    check_name(name)?;
    let size = text.len() + srdf.map_or(0, |s| s.text.len());
    if size > max_model_bytes {
        return Err(Error::LimitExceeded {
            what: "model document size (bytes)".into(),
            limit: max_model_bytes as u64,
            got: size as u64,
        });
    }
    let mut model = parse_model_with(format, text, options)?;
    let mut warnings = Vec::new();
    if let Some(s) = srdf {
        if format == ModelFormat::Dh {
            return Err(Error::invalid(
                "srdf",
                "an SRDF goes with a URDF or an MJCF model, not a DH table",
            ));
        }
        let (semantic, skipped) = crate::model::srdf::parse_srdf_with(s.text, &model, s.lenient)?;
        model.semantic = semantic;
        warnings = skipped;
    }
    let id = content_id(&model);
    Ok(Arc::new(ModelEntry {
        name: name.to_string(),
        id,
        model: Arc::new(model),
        bundled,
        format,
        warnings,
    }))
}

/// A stored record parsed for the cache (`prepare` of its document).
pub fn prepare_stored(max_model_bytes: usize, m: &StoredModel) -> Result<Arc<ModelEntry>> {
    prepare(
        max_model_bytes,
        &m.name,
        m.format,
        &m.document,
        m.srdf.as_deref().map(|text| Srdf {
            text,
            lenient: m.srdf_lenient,
        }),
        &LoadOptions {
            floating_base: m.floating_base,
        },
        false,
    )
}

/// What [`Registry::apply_synced`] did with a model another replica stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Synced {
    /// Cached (new or replacing another version).
    Applied,
    /// The cache has this content already, or a newer change of the name.
    Current,
    /// Not cached, with why (a bundled robot of that name, the cache full).
    Refused(String),
}

impl Registry {
    /// An empty cache with its limits.
    pub fn new(max_models: usize, max_model_bytes: usize) -> Self {
        Self {
            models: RwLock::new(BTreeMap::new()),
            max_models,
            max_model_bytes,
            store: OnceLock::new(),
            changes: Mutex::new(()),
        }
    }

    /// From now on, every upload, replacement and deletion of a model that is not
    /// bundled is written to `store` before it is made (`crate::store::restore::restore`
    /// loads the store's records first, then calls this).
    pub fn attach_store(&self, store: Box<dyn ModelStore>) -> Result<()> {
        self.store.set(store).map_err(|_| Error::Unavailable {
            message: "a model store is attached already".into(),
        })
    }

    fn change(&self) -> std::sync::MutexGuard<'_, ()> {
        self.changes.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Largest accepted model document (bytes).
    pub fn max_model_bytes(&self) -> usize {
        self.max_model_bytes
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, BTreeMap<String, Arc<ModelEntry>>> {
        // A panic while holding the lock cannot leave the map torn (every write is a
        // single insert/remove), so a poisoned lock is still consistent.
        self.models.read().unwrap_or_else(|e| e.into_inner())
    }

    fn write(&self) -> std::sync::RwLockWriteGuard<'_, BTreeMap<String, Arc<ModelEntry>>> {
        self.models.write().unwrap_or_else(|e| e.into_inner())
    }

    /// The model named `key`, or whose id is `key`.
    pub fn get(&self, key: &str) -> Result<Arc<ModelEntry>> {
        let models = self.read();
        if let Some(e) = models.get(key) {
            return Ok(e.clone());
        }
        if key.starts_with("sha256:") {
            return match models.values().find(|e| e.id == key) {
                Some(e) => Ok(e.clone()),
                None => Err(Error::UnknownRobotId {
                    id: key.to_string(),
                }),
            };
        }
        let near = crate::error::nearest(key, models.keys().map(String::as_str));
        Err(Error::UnknownRobot {
            name: key.to_string(),
            hint: format!(
                "{} (the cached robots: GET /v1/robots, gRPC Robots.List)",
                crate::error::did_you_mean(&near)
            ),
        })
    }

    /// All cached models, by name.
    pub fn list(&self) -> Vec<Arc<ModelEntry>> {
        self.read().values().cloned().collect()
    }

    /// Number of cached models.
    pub fn len(&self) -> usize {
        self.read().len()
    }

    /// True when no model is cached.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Parses and caches a model under `name`.
    ///
    /// Same content under the same name → [`UploadOutcome::Unchanged`]; different
    /// content under an existing name → [`Error::AlreadyExists`] unless `replace`;
    /// bundled models are never replaced. With a model store attached, a new or
    /// replacing model is written to it first: a failed write is
    /// [`Error::StoreUnavailable`] and leaves the cache as it was.
    pub fn upload(
        &self,
        name: &str,
        format: ModelFormat,
        text: &str,
        srdf: Option<Srdf<'_>>,
        replace: bool,
        bundled: bool,
    ) -> Result<(Arc<ModelEntry>, UploadOutcome)> {
        self.upload_with(
            name,
            format,
            text,
            srdf,
            &LoadOptions::default(),
            replace,
            bundled,
        )
    }

    /// [`Registry::upload`] with load options ([`LoadOptions::floating_base`]). Models
    /// with ball joints (a floating base, a URDF `floating`, an MJCF `free` or `ball`
    /// joint; nq ≠ nv) and planar joints are served like any other.
    #[allow(clippy::too_many_arguments)]
    pub fn upload_with(
        &self,
        name: &str,
        format: ModelFormat,
        text: &str,
        srdf: Option<Srdf<'_>>,
        options: &LoadOptions,
        replace: bool,
        bundled: bool,
    ) -> Result<(Arc<ModelEntry>, UploadOutcome)> {
        let entry = prepare(
            self.max_model_bytes,
            name,
            format,
            text,
            srdf,
            options,
            bundled,
        )?;
        let _change = self.change();
        let models = self.read();
        let outcome = match models.get(name) {
            Some(old) if old.id == entry.id => return Ok((old.clone(), UploadOutcome::Unchanged)),
            Some(old) if old.bundled => {
                return Err(Error::FailedPrecondition {
                    message: format!(
                        "robot `{name}` is bundled and cannot be replaced; upload under another name"
                    ),
                });
            }
            Some(old) if !replace => {
                return Err(Error::AlreadyExists {
                    name: name.to_string(),
                    id: old.id.clone(),
                });
            }
            Some(_) => UploadOutcome::Replaced,
            None => {
                if models.len() >= self.max_models {
                    return Err(Error::CacheFull {
                        limit: self.max_models as u64,
                    });
                }
                UploadOutcome::Created
            }
        };
        drop(models);
        // Recorded before it is cached: an upload that is answered is on disk.
        if let (false, Some(store)) = (bundled, self.store.get()) {
            store.put(&StoredModel {
                name: name.to_string(),
                format,
                id: entry.id.clone(),
                document: text.to_string(),
                srdf: srdf.map(|s| s.text.to_string()),
                srdf_lenient: srdf.is_some_and(|s| s.lenient),
                floating_base: options.floating_base,
            })?;
        }
        self.write().insert(name.to_string(), entry.clone());
        Ok((entry, outcome))
    }

    /// Removes a model (by name or id). Bundled models are refused.
    pub fn delete(&self, key: &str) -> Result<Arc<ModelEntry>> {
        let _change = self.change();
        let entry = self.get(key)?;
        if entry.bundled {
            return Err(Error::FailedPrecondition {
                message: format!("robot `{}` is bundled and cannot be deleted", entry.name),
            });
        }
        if let Some(store) = self.store.get() {
            store.remove(&entry.name)?;
        }
        let mut models = self.write();
        match models.get(&entry.name) {
            Some(cur) if Arc::ptr_eq(cur, &entry) => {
                models.remove(&entry.name);
                Ok(entry)
            }
            // Replaced or deleted concurrently: report what the caller asked for.
            _ => Err(Error::UnknownRobot {
                name: key.to_string(),
                hint: " (it was deleted or replaced concurrently)".into(),
            }),
        }
    }

    /// Caches `entry`, read from a shared store where another replica (or this one)
    /// recorded it, without writing it back. Under the change lock, `newer()` says
    /// whether the store's version is newer than the last change of the name this
    /// replica applied (and, if so, records it); an older one is [`Synced::Current`].
    pub fn apply_synced(&self, entry: Arc<ModelEntry>, newer: impl FnOnce() -> bool) -> Synced {
        let _change = self.change();
        let models = self.read();
        match models.get(&entry.name) {
            Some(old) if old.bundled => {
                return Synced::Refused(format!(
                    "`{}` is a bundled robot here (id {}); the shared store's `{}` (id {}) \
                     is not served by this replica",
                    entry.name, old.id, entry.name, entry.id
                ));
            }
            None if models.len() >= self.max_models => {
                return Synced::Refused(format!(
                    "the cache is full ({} models, --max-models)",
                    self.max_models
                ));
            }
            _ => {}
        }
        let same = models
            .get(&entry.name)
            .is_some_and(|old| old.id == entry.id);
        drop(models);
        if !newer() || same {
            return Synced::Current;
        }
        self.write().insert(entry.name.clone(), entry);
        Synced::Applied
    }

    /// Removes the uploaded model `name` because the shared store no longer has it, if
    /// `newer()` (under the change lock, as for [`Registry::apply_synced`]). True when
    /// it was removed.
    pub fn forget_synced(&self, name: &str, newer: impl FnOnce() -> bool) -> bool {
        let _change = self.change();
        let present = self.read().get(name).is_some_and(|e| !e.bundled);
        if !present || !newer() {
            return false;
        }
        self.write().remove(name).is_some()
    }

    /// Loads every `*.urdf`, `*.dh.json`, `*.mjcf` and `*.mjcf.xml` of `dir` as bundled
    /// models, named by the file name without its extension (a DH table or MJCF
    /// document whose URDF twin exists is named `<stem>_dh` / `<stem>_mjcf`). Returns
    /// the names loaded.
    pub fn load_dir(&self, dir: &std::path::Path) -> Result<Vec<String>> {
        let mut paths: Vec<_> = std::fs::read_dir(dir)
            .map_err(|e| Error::model(format!("robots dir {}: {e}", dir.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| ModelFormat::from_path(p).is_some())
            .collect();
        paths.sort();
        let mut names = Vec::new();
        for p in paths {
            let Some(format) = ModelFormat::from_path(&p) else {
                continue;
            };
            let file = p.file_name().and_then(|s| s.to_str()).unwrap_or_default();
            // `x.urdf` → `x`; `x.dh.json` → `x`, or `x_dh` when `x.urdf` exists too;
            // `x.mjcf` / `x.mjcf.xml` → `x`, or `x_mjcf` when `x.urdf` exists too.
            let twin = |stem: &str, suffix: &str| {
                if dir.join(format!("{stem}.urdf")).exists() {
                    format!("{stem}_{suffix}")
                } else {
                    stem.to_string()
                }
            };
            let name = match format {
                ModelFormat::Urdf => file.trim_end_matches(".urdf").to_string(),
                ModelFormat::Dh => twin(file.trim_end_matches(".dh.json"), "dh"),
                ModelFormat::Mjcf => twin(
                    file.trim_end_matches(".xml").trim_end_matches(".mjcf"),
                    "mjcf",
                ),
            };
            let text = std::fs::read_to_string(&p)
                .map_err(|e| Error::model(format!("{}: {e}", p.display())))?;
            // `x.srdf` beside `x.urdf` (or `x.mjcf`) is its semantic description.
            let srdf_path = match format {
                ModelFormat::Urdf => Some(dir.join(file.replace(".urdf", ".srdf"))),
                ModelFormat::Mjcf => Some(dir.join(format!("{name}.srdf"))),
                ModelFormat::Dh => None,
            }
            .filter(|p| p.is_file());
            let srdf = srdf_path
                .map(|sp| {
                    std::fs::read_to_string(&sp)
                        .map_err(|e| Error::model(format!("{}: {e}", sp.display())))
                })
                .transpose()?;
            let srdf = srdf.as_deref().map(|text| Srdf {
                text,
                lenient: false,
            });
            self.upload(&name, format, &text, srdf, false, true)
                .map_err(|e| Error::model(format!("{}: {e}", p.display())))?;
            names.push(name);
        }
        Ok(names)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLANAR: &str = r#"<robot name="p"><link name="a"/><link name="b"/>
      <joint name="pl" type="planar"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>
    </robot>"#;

    /// Floating bases, ball and planar joints are served (nq and nv as the model says).
    #[test]
    fn ball_and_planar_joints_are_served() {
        let r = Registry::new(10, 1 << 20);
        let (e, _) = r
            .upload("p", ModelFormat::Urdf, PLANAR, None, false, false)
            .expect("planar");
        assert_eq!(e.model.joint_names(), ["pl/x", "pl/y", "pl/theta"]);
        let float = LoadOptions {
            floating_base: true,
        };
        let (e, _) = r
            .upload_with("f", ModelFormat::Urdf, PLANAR, None, &float, false, false)
            .expect("a floating base");
        assert_eq!((e.model.nq(), e.model.nv()), (10, 9));
        assert_eq!(e.model.first_ball(), Some("root_joint"));
        let floating = PLANAR.replace(r#"type="planar""#, r#"type="floating""#);
        let (e, _) = r
            .upload("g", ModelFormat::Urdf, &floating, None, false, false)
            .expect("a floating joint");
        assert_eq!((e.model.nq(), e.model.nv()), (7, 6));
        let ball = r#"<mujoco><worldbody><body name="b"><joint name="sh" type="ball"/>
            </body></worldbody></mujoco>"#;
        let (e, _) = r
            .upload("m", ModelFormat::Mjcf, ball, None, false, false)
            .expect("a ball joint");
        assert_eq!(e.model.q_names(), ["sh/qw", "sh/qx", "sh/qy", "sh/qz"]);
        assert_eq!(r.len(), 4);
    }
}
