//! The model store: uploaded robots written to durable storage before the upload is
//! answered, and read back at start (`--model-store DIR`).
//!
//! [`ModelStore`] is the seam: the registry calls [`ModelStore::put`] and
//! [`ModelStore::remove`] while it holds its change lock, before it changes the cache,
//! and `store::restore` loads [`ModelStore::load`]'s records at start. [`DirStore`] is
//! the one-machine store, a directory of one record per name; a shared store (another
//! engine, for many replicas) is another implementation of the same trait.
//!
//! # A record
//! `<name>.model`: one line of JSON (the header), then the model document's bytes,
//! then the SRDF's bytes if there is one:
//! ```text
//! {"kinserve_model_store":1,"name":"arm","format":"urdf","id":"sha256:…","document_bytes":812,"srdf_bytes":null,"sha256":"…"}
//! <robot name="arm">…</robot>
//! ```
//! The header's `sha256` is that of everything after the header line, and the byte
//! counts say where the document ends, so a truncated, extended or altered record is
//! recognised and skipped. Names are `[A-Za-z0-9_.-]{1,128}` ([`crate::registry`]
//! checks them before anything is stored): no `/`, no NUL, and with the `.model`
//! suffix never `.` or `..`, so a name is a file name of this directory and nothing
//! else.
//!
//! # Crash safety
//! [`DirStore::put`] writes `<name>.model.tmp`, fsyncs it, renames it onto
//! `<name>.model` and fsyncs the directory; only then does the registry change its
//! cache and the client get its answer. A crash before the rename leaves the old
//! record (or none) and a `.tmp` file, removed at the next start; a crash after it
//! leaves the new record. [`DirStore::remove`] unlinks the record and fsyncs the
//! directory. The registry serialises its changes, so there is at most one `.tmp` file
//! at a time, and a lock on `.lock` (held while the process lives, released by the
//! kernel when it dies, SIGKILL included) keeps a second kinserve off the directory.

pub mod restore;
pub mod shared;

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
use crate::model::ModelFormat;

/// What is stored of an uploaded model: enough to rebuild its cache entry exactly.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoredModel {
    /// The name it is cached under.
    pub name: String,
    /// The format of [`Self::document`].
    pub format: ModelFormat,
    /// The content id the upload was given (`sha256:…`); checked against the id the
    /// document gives when it is loaded again.
    pub id: String,
    /// The model document as uploaded.
    pub document: String,
    /// The SRDF uploaded with it, if any.
    pub srdf: Option<String>,
    /// The SRDF was uploaded with `srdf_lenient` (read the same way again).
    pub srdf_lenient: bool,
    /// The model was uploaded with `floating_base` (loaded the same way again).
    pub floating_base: bool,
}

/// What [`ModelStore::load`] found: the records, each with where it came from (a file
/// name), and what could not be read, with why.
#[derive(Debug, Default)]
pub struct Loaded {
    /// `(origin, record)`, in a stable order (by name).
    pub models: Vec<(String, StoredModel)>,
    /// `(origin, why)` of every entry that is not a readable record.
    pub problems: Vec<(String, String)>,
}

/// Where uploaded models are kept. Every method is synchronous and may block (the
/// registry calls them on a blocking thread, as uploads parse there); an `Err` is a
/// change that did not happen, reported to the client as
/// [`Error::StoreUnavailable`].
pub trait ModelStore: Send + Sync + std::fmt::Debug {
    /// Where the store is, for logs (`directory /var/lib/kinserve`).
    fn describe(&self) -> String;
    /// Records `model` durably, replacing the record of its name.
    fn put(&self, model: &StoredModel) -> Result<()>;
    /// Removes the record of `name` durably (no record: nothing to do).
    fn remove(&self, name: &str) -> Result<()>;
    /// Every record; an unreadable one is a problem, not an error (an `Err` is a store
    /// that cannot be read at all).
    fn load(&self) -> Result<Loaded>;
}

impl<T: ModelStore> ModelStore for std::sync::Arc<T> {
    fn describe(&self) -> String {
        (**self).describe()
    }
    fn put(&self, model: &StoredModel) -> Result<()> {
        (**self).put(model)
    }
    fn remove(&self, name: &str) -> Result<()> {
        (**self).remove(name)
    }
    fn load(&self) -> Result<Loaded> {
        (**self).load()
    }
}

/// Version of the record format (the header's `kinserve_model_store`).
const FORMAT_VERSION: u32 = 1;
/// Suffix of a record file.
const RECORD: &str = ".model";
/// Suffix of a record being written.
const TEMPORARY: &str = ".tmp";
/// The lock file.
const LOCK: &str = ".lock";

/// The header line of a record.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    kinserve_model_store: u32,
    name: String,
    format: String,
    id: String,
    document_bytes: usize,
    srdf_bytes: Option<usize>,
    /// Absent (false) in records written before the option existed.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    srdf_lenient: bool,
    /// Absent (false) in records written before the option existed.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    floating_base: bool,
    sha256: String,
}

fn format_name(f: ModelFormat) -> &'static str {
    match f {
        ModelFormat::Urdf => "urdf",
        ModelFormat::Dh => "dh",
        ModelFormat::Mjcf => "mjcf",
    }
}

fn format_of(name: &str) -> Option<ModelFormat> {
    match name {
        "urdf" => Some(ModelFormat::Urdf),
        "dh" => Some(ModelFormat::Dh),
        "mjcf" => Some(ModelFormat::Mjcf),
        _ => None,
    }
}

/// The bytes of a record file.
pub(crate) fn encode(m: &StoredModel) -> Vec<u8> {
    let srdf = m.srdf.as_deref();
    let mut h = Sha256::new();
    h.update(m.document.as_bytes());
    h.update(srdf.unwrap_or("").as_bytes());
    let header = Header {
        kinserve_model_store: FORMAT_VERSION,
        name: m.name.clone(),
        format: format_name(m.format).into(),
        id: m.id.clone(),
        document_bytes: m.document.len(),
        srdf_bytes: srdf.map(str::len),
        srdf_lenient: m.srdf_lenient,
        floating_base: m.floating_base,
        sha256: hex::encode(h.finalize()),
    };
    let mut out = serde_json::to_vec(&header).expect("a header serialises");
    out.push(b'\n');
    out.extend_from_slice(m.document.as_bytes());
    out.extend_from_slice(srdf.unwrap_or("").as_bytes());
    out
}

/// A record file's bytes back, or why they are not a record (of `name`, the file's).
pub(crate) fn decode(bytes: &[u8], name: &str) -> std::result::Result<StoredModel, String> {
    let Some(nl) = bytes.iter().position(|b| *b == b'\n') else {
        return Err("not a kinserve model record (no header line)".into());
    };
    let header: Header = serde_json::from_slice(&bytes[..nl])
        .map_err(|e| format!("not a kinserve model record (header: {e})"))?;
    if header.kinserve_model_store != FORMAT_VERSION {
        return Err(format!(
            "record format {} is not the one this version reads ({FORMAT_VERSION})",
            header.kinserve_model_store
        ));
    }
    if header.name != name {
        return Err(format!(
            "the record is of `{}`, not of `{name}` as its file name says",
            header.name
        ));
    }
    let format = format_of(&header.format)
        .ok_or_else(|| format!("unknown model format `{}`", header.format))?;
    let body = &bytes[nl + 1..];
    let want = header.document_bytes + header.srdf_bytes.unwrap_or(0);
    if body.len() != want {
        return Err(format!(
            "truncated or extended: {} bytes after the header, the header says {want}",
            body.len()
        ));
    }
    if hex::encode(Sha256::digest(body)) != header.sha256 {
        return Err("corrupt: the checksum does not match the contents".into());
    }
    let (doc, srdf) = body.split_at(header.document_bytes);
    let text = |b: &[u8], what: &str| {
        String::from_utf8(b.to_vec()).map_err(|_| format!("corrupt: the {what} is not UTF-8"))
    };
    Ok(StoredModel {
        name: header.name,
        format,
        id: header.id,
        document: text(doc, "document")?,
        srdf: header.srdf_bytes.map(|_| text(srdf, "SRDF")).transpose()?,
        srdf_lenient: header.srdf_lenient,
        floating_base: header.floating_base,
    })
}

/// The one-machine store: a directory with one record file per name (see the module
/// documentation).
#[derive(Debug)]
pub struct DirStore {
    dir: PathBuf,
    /// Holds the directory's lock while the store lives.
    _lock: File,
}

fn io(what: String, e: std::io::Error) -> Error {
    Error::StoreUnavailable {
        message: format!("{what}: {e}"),
    }
}

/// Fsyncs a directory, so that the renames and unlinks in it are durable.
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

impl DirStore {
    /// Opens (creating it if needed) the store in `dir`: takes its lock (another
    /// kinserve holding it is an error), checks that file names are case-sensitive
    /// there, and removes the temporary files a crash left.
    pub fn open(dir: &Path) -> Result<Self> {
        let at = |what: &str, e| io(format!("{what} {}", dir.display()), e);
        std::fs::create_dir_all(dir).map_err(|e| at("cannot create the model store", e))?;
        let lock = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(dir.join(LOCK))
            .map_err(|e| at("cannot open the lock of the model store", e))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(Error::StoreUnavailable {
                    message: format!(
                        "the model store {} is in use by another process (its .lock is \
                         held): one kinserve per directory",
                        dir.display()
                    ),
                });
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(at("cannot lock the model store", e));
            }
        }
        let store = Self {
            dir: dir.to_path_buf(),
            _lock: lock,
        };
        store.check_case_sensitive()?;
        let mut removed = false;
        for entry in std::fs::read_dir(dir).map_err(|e| at("cannot read the model store", e))? {
            let entry = entry.map_err(|e| at("cannot read the model store", e))?;
            let file = entry.file_name();
            let file = file.to_string_lossy();
            if file.ends_with(TEMPORARY) && entry.path().is_file() {
                tracing::warn!(file = %file, "model store: removing a partly written record left by a crash");
                std::fs::remove_file(entry.path())
                    .map_err(|e| io(format!("cannot remove {}", entry.path().display()), e))?;
                removed = true;
            }
        }
        if removed {
            sync_dir(dir).map_err(|e| at("cannot sync the model store", e))?;
        }
        Ok(store)
    }

    /// Names differing only in case (`Arm`, `arm`) are different robots: on a
    /// case-insensitive file system their records would be one file.
    fn check_case_sensitive(&self) -> Result<()> {
        let upper = self.dir.join(".CASE-PROBE.tmp");
        let lower = self.dir.join(".case-probe.tmp");
        File::create(&upper).map_err(|e| io(format!("cannot write {}", upper.display()), e))?;
        let folded = lower.exists();
        let _ = std::fs::remove_file(&upper);
        if folded {
            return Err(Error::StoreUnavailable {
                message: format!(
                    "the model store {} is on a case-insensitive file system: robot names \
                     are case-sensitive, put the store on a case-sensitive one",
                    self.dir.display()
                ),
            });
        }
        Ok(())
    }

    fn record(&self, name: &str) -> PathBuf {
        self.dir.join(format!("{name}{RECORD}"))
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl ModelStore for DirStore {
    fn describe(&self) -> String {
        format!("directory {}", self.dir.display())
    }

    fn put(&self, model: &StoredModel) -> Result<()> {
        let path = self.record(&model.name);
        let tmp = self.dir.join(format!("{}{RECORD}{TEMPORARY}", model.name));
        let write = || -> std::io::Result<()> {
            let mut f = File::create(&tmp)?;
            f.write_all(&encode(model))?;
            f.sync_all()
        };
        if let Err(e) = write() {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(
                format!(
                    "cannot write {} (the upload of `{}` was not applied)",
                    tmp.display(),
                    model.name
                ),
                e,
            ));
        }
        if let Err(e) = std::fs::rename(&tmp, &path) {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(
                format!(
                    "cannot rename {} onto {} (the upload of `{}` was not applied)",
                    tmp.display(),
                    path.display(),
                    model.name
                ),
                e,
            ));
        }
        // After the rename the new record is in place but may not be durable yet: an
        // error here is an answer the client must not take as a success, though the
        // record may survive a crash (as a lost answer's would).
        sync_dir(&self.dir).map_err(|e| {
            io(
                format!(
                    "cannot sync the directory {} after writing `{}` (the upload was not \
                     applied to the cache; its record may remain after a restart)",
                    self.dir.display(),
                    model.name
                ),
                e,
            )
        })
    }

    fn remove(&self, name: &str) -> Result<()> {
        let path = self.record(name);
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => {
                return Err(io(
                    format!(
                        "cannot remove {} (`{name}` was not deleted)",
                        path.display()
                    ),
                    e,
                ));
            }
        }
        sync_dir(&self.dir).map_err(|e| {
            io(
                format!(
                    "cannot sync the directory {} after removing `{name}` (it was not \
                     deleted from the cache; its record may return after a restart)",
                    self.dir.display()
                ),
                e,
            )
        })
    }

    fn load(&self) -> Result<Loaded> {
        let mut files: Vec<(String, PathBuf)> = std::fs::read_dir(&self.dir)
            .map_err(|e| io(format!("cannot read {}", self.dir.display()), e))?
            .filter_map(|e| e.ok())
            .map(|e| (e.file_name().to_string_lossy().into_owned(), e.path()))
            .filter(|(f, _)| f != LOCK)
            .collect();
        files.sort();
        let mut out = Loaded::default();
        for (file, path) in files {
            let Some(name) = file.strip_suffix(RECORD).filter(|_| path.is_file()) else {
                out.problems.push((
                    file,
                    "foreign: not a kinserve model record (`<name>.model`)".into(),
                ));
                continue;
            };
            match std::fs::read(&path) {
                Err(e) => out.problems.push((file, format!("cannot be read: {e}"))),
                Ok(bytes) => match decode(&bytes, name) {
                    Ok(m) => out.models.push((file, m)),
                    Err(why) => out.problems.push((file, why)),
                },
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("kinserve-store-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn arm(name: &str, srdf: Option<&str>) -> StoredModel {
        StoredModel {
            name: name.into(),
            format: ModelFormat::Urdf,
            id: "sha256:00".into(),
            document: "<robot name=\"a\">é\n</robot>".into(),
            srdf: srdf.map(Into::into),
            srdf_lenient: false,
            floating_base: false,
        }
    }

    #[test]
    fn records_round_trip_and_damage_is_recognised() {
        let lenient = StoredModel {
            srdf_lenient: true,
            ..arm("l", Some("<robot/>"))
        };
        for m in [
            arm("a", None),
            arm("b.c-d_e", Some("<robot/>")),
            arm("x", Some("")),
            lenient,
        ] {
            let bytes = encode(&m);
            assert_eq!(decode(&bytes, &m.name), Ok(m.clone()));
            // Every truncation is recognised (never a shorter model).
            for cut in 0..bytes.len() {
                assert!(decode(&bytes[..cut], &m.name).is_err(), "cut at {cut}");
            }
            let mut longer = bytes.clone();
            longer.push(b' ');
            assert!(
                decode(&longer, &m.name)
                    .expect_err("refused")
                    .contains("extended")
            );
            let mut flipped = bytes.clone();
            let last = flipped.len() - 2;
            flipped[last] ^= 1;
            assert!(
                decode(&flipped, &m.name)
                    .expect_err("refused")
                    .contains("checksum")
            );
            assert!(
                decode(&bytes, "other")
                    .expect_err("refused")
                    .contains("not of `other`")
            );
        }
        assert!(
            decode(b"{\"x\":1}\n", "a")
                .expect_err("refused")
                .contains("not a kinserve")
        );
    }

    #[test]
    fn put_remove_load_and_leftovers() {
        let dir = temp_dir("unit");
        let store = DirStore::open(&dir).expect("open");
        store.put(&arm("a", None)).expect("put");
        store.put(&arm("b", Some("<robot/>"))).expect("put");
        let mut a2 = arm("a", None);
        a2.document = "<robot name=\"a2\"/>".into();
        store.put(&a2).expect("replace");
        store.remove("b").expect("remove");
        store.remove("never").expect("removing nothing is fine");
        std::fs::write(dir.join("README.txt"), "hello").expect("write");
        std::fs::write(dir.join("c.model"), "garbage").expect("write");
        let l = store.load().expect("load");
        assert_eq!(l.models, vec![("a.model".to_string(), a2)]);
        let files: Vec<&str> = l.problems.iter().map(|(f, _)| f.as_str()).collect();
        assert_eq!(files, ["README.txt", "c.model"], "{:?}", l.problems);
        // A second store on the same directory is refused while the first lives.
        let e = DirStore::open(&dir).expect_err("locked");
        assert!(e.to_string().contains("in use by another process"), "{e}");
        drop(store);
        // A crash's leftover is removed at open.
        std::fs::write(dir.join("d.model.tmp"), "half").expect("write");
        let store = DirStore::open(&dir).expect("open again");
        assert!(!dir.join("d.model.tmp").exists());
        // A failing write is an error (the directory is gone) and leaves nothing.
        std::fs::remove_dir_all(&dir).expect("rm");
        let e = store.put(&arm("e", None)).expect_err("no directory");
        assert!(
            matches!(e, Error::StoreUnavailable { .. }) && e.to_string().contains("e.model.tmp"),
            "{e}"
        );
    }
}
