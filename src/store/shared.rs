//! The shared store (`--shared-store redis://host:port/db`): uploaded robots kept in
//! Redis and shared by every replica pointing at it (docs/model-store.md).
//!
//! # Keys (prefix `kinserve:`)
//! * `kinserve:model:<name>`: a hash, `record` = the same record bytes as a
//!   [`super::DirStore`] file (header line, document, SRDF), `version` = the value of
//!   the counter when it was written, `id` = the content id;
//! * `kinserve:names`: the set of names;
//! * `kinserve:id:<id>`: the set of names whose record has content id `<id>` (for a
//!   request naming a robot by id);
//! * `kinserve:version`: a counter, incremented by every change;
//! * channel `kinserve:changes`: every change publishes `<version> put|del <name>`.
//!
//! A put or a removal is one Lua script (atomic: the counter, the record, the set and
//! the message change together). Each replica remembers, per name, the version of the
//! last change it applied, and applies a change read from the store only when it is
//! newer: a message that arrives late, twice, or after a full resynchronisation never
//! brings an older version back.
//!
//! # Propagation
//! A subscriber task ([`run_sync`]) applies each message (it reads the name's record
//! again, parses it on a blocking thread, caches it), and once a second compares the
//! counter with the last one it saw: a message lost while the subscription was down
//! is caught by a full resynchronisation then. After a lost connection it reconnects
//! with back-off (0.1 s doubling to 2 s) and resynchronises in full.

use std::collections::{BTreeSet, HashMap};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::error::{Error, Result};
use crate::registry::{Registry, Synced, prepare_stored};
use crate::store::{Loaded, ModelStore, StoredModel, decode, encode};

/// Prefix of every key and of the channel.
const PREFIX: &str = "kinserve:";
/// Longest a connection attempt waits.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(1);
/// Longest a command waits for its answer.
const IO_TIMEOUT: Duration = Duration::from_secs(2);
/// How often the counter is compared (the bound on a change lost in transit).
pub const POLL: Duration = Duration::from_secs(1);
/// Longest wait between two reconnection attempts.
const MAX_BACKOFF: Duration = Duration::from_secs(2);

const PUT: &str = r"
local v = redis.call('INCR', KEYS[3])
local old = redis.call('HGET', KEYS[1], 'id')
if old then redis.call('SREM', ARGV[5] .. old, ARGV[2]) end
redis.call('HSET', KEYS[1], 'record', ARGV[1], 'version', v, 'id', ARGV[4])
redis.call('SADD', ARGV[5] .. ARGV[4], ARGV[2])
redis.call('SADD', KEYS[2], ARGV[2])
redis.call('PUBLISH', ARGV[3], v .. ' put ' .. ARGV[2])
return v
";

const REMOVE: &str = r"
local v = redis.call('INCR', KEYS[3])
local old = redis.call('HGET', KEYS[1], 'id')
if old then redis.call('SREM', ARGV[3] .. old, ARGV[1]) end
redis.call('DEL', KEYS[1])
redis.call('SREM', KEYS[2], ARGV[1])
redis.call('PUBLISH', ARGV[2], v .. ' del ' .. ARGV[1])
return v
";

const FETCH: &str = r"
return {redis.call('HGET', KEYS[1], 'record'), redis.call('HGET', KEYS[1], 'version'), redis.call('GET', KEYS[2])}
";

/// A record's bytes and version (`None`: absent), and the counter when it was read.
type Fetched = (Option<(Vec<u8>, u64)>, u64);

/// The Redis store (see the module documentation).
pub struct RedisStore {
    url: String,
    client: redis::Client,
    connection: Mutex<Option<redis::Connection>>,
    /// Per name, the version of the last change this replica applied.
    applied: Mutex<HashMap<String, u64>>,
    /// The counter at the last synchronisation.
    seen: AtomicU64,
    /// Connected and synchronised (false: the reason is in `problem`).
    healthy: AtomicBool,
    problem: Mutex<String>,
    max_model_bytes: usize,
}

impl std::fmt::Debug for RedisStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RedisStore")
            .field("url", &self.url)
            .finish()
    }
}

fn key(name: &str) -> String {
    format!("{PREFIX}model:{name}")
}
fn names_key() -> String {
    format!("{PREFIX}names")
}
fn version_key() -> String {
    format!("{PREFIX}version")
}
/// Prefix of the sets of names by content id (`kinserve:id:<id>`).
fn id_prefix() -> String {
    format!("{PREFIX}id:")
}
/// The channel of changes.
pub fn channel() -> String {
    format!("{PREFIX}changes")
}

/// The URL without its password (for logs and messages).
fn redact(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(s), Some(at)) if at > s => format!("{}://…@{}", &url[..s], &url[at + 1..]),
        _ => url.to_string(),
    }
}

impl RedisStore {
    /// Checks `url` (`redis://[:password@]host[:port][/db]`); does not connect (the
    /// store may come up later: [`run_sync`] keeps trying).
    pub fn open(url: &str, max_model_bytes: usize) -> Result<Self> {
        let bad = |why: String| Error::InvalidArgument {
            field: "--shared-store".into(),
            message: format!(
                "`{}` is not a shared store URL (redis://host:port/db): {why}",
                redact(url)
            ),
        };
        if !url.starts_with("redis://") {
            return Err(bad("only redis:// is supported".into()));
        }
        let client = redis::Client::open(url).map_err(|e| bad(e.to_string()))?;
        Ok(Self {
            url: redact(url),
            client,
            connection: Mutex::new(None),
            applied: Mutex::new(HashMap::new()),
            seen: AtomicU64::new(0),
            healthy: AtomicBool::new(false),
            problem: Mutex::new("not connected yet".into()),
            max_model_bytes,
        })
    }

    /// The client (for the subscription).
    pub fn client(&self) -> &redis::Client {
        &self.client
    }

    /// None when connected and synchronised; otherwise what is wrong.
    pub fn degraded(&self) -> Option<String> {
        if self.healthy.load(Ordering::SeqCst) {
            None
        } else {
            Some(format!(
                "shared store {}: {} (robots held are served; uploads and deletions \
                 answer 503 store_unavailable)",
                self.url,
                self.problem.lock().unwrap_or_else(|e| e.into_inner())
            ))
        }
    }

    fn set_health(&self, ok: bool, problem: &str) {
        if !ok {
            *self.problem.lock().unwrap_or_else(|e| e.into_inner()) = problem.to_string();
        }
        let was = self.healthy.swap(ok, Ordering::SeqCst);
        if was != ok {
            if ok {
                tracing::info!(store = %self.url, "shared store: connected and synchronised");
            } else {
                tracing::warn!(store = %self.url, "shared store: degraded: {problem}");
            }
        }
    }

    fn unavailable(&self, what: &str, e: &redis::RedisError) -> Error {
        Error::StoreUnavailable {
            message: format!("shared store {}: {what}: {e}", self.url),
        }
    }

    /// Runs `f` on the connection (connecting first if needed); an error drops it.
    fn with<T>(
        &self,
        what: &str,
        f: impl FnOnce(&mut redis::Connection) -> redis::RedisResult<T>,
    ) -> Result<T> {
        let mut slot = self.connection.lock().unwrap_or_else(|e| e.into_inner());
        if slot.is_none() {
            let c = self
                .client
                .get_connection_with_timeout(CONNECT_TIMEOUT)
                .and_then(|c| {
                    c.set_read_timeout(Some(IO_TIMEOUT))?;
                    c.set_write_timeout(Some(IO_TIMEOUT))?;
                    Ok(c)
                })
                .map_err(|e| {
                    let err = self.unavailable(&format!("cannot connect ({what})"), &e);
                    self.set_health(false, &format!("cannot connect: {e}"));
                    err
                })?;
            *slot = Some(c);
        }
        let conn = slot.as_mut().expect("connected above");
        match f(conn) {
            Ok(v) => Ok(v),
            Err(e) => {
                if e.is_io_error() || e.is_connection_dropped() || e.is_timeout() {
                    *slot = None;
                    self.set_health(false, &e.to_string());
                }
                Err(self.unavailable(what, &e))
            }
        }
    }

    fn note_applied(&self, name: &str, version: u64) {
        let mut a = self.applied.lock().unwrap_or_else(|e| e.into_inner());
        let v = a.entry(name.to_string()).or_default();
        *v = (*v).max(version);
    }

    /// True (and recorded) when `version` is newer than the last change of `name`
    /// this replica applied.
    fn newer(&self, name: &str, version: u64) -> bool {
        let mut a = self.applied.lock().unwrap_or_else(|e| e.into_inner());
        let v = a.entry(name.to_string()).or_default();
        if version > *v {
            *v = version;
            true
        } else {
            false
        }
    }

    /// The record of `name` with its version, or `None` with the counter.
    fn fetch(&self, name: &str) -> Result<Fetched> {
        let (record, version, counter): (Option<Vec<u8>>, Option<u64>, Option<u64>) =
            self.with(&format!("cannot read `{name}`"), |c| {
                redis::Script::new(FETCH)
                    .key(key(name))
                    .key(version_key())
                    .invoke(c)
            })?;
        Ok((record.zip(version), counter.unwrap_or(0)))
    }

    /// Brings the cached `name` to the store's state (blocking: the caller is on a
    /// blocking thread). `Ok(true)`: the store has it (and it is cached, unless refused).
    pub fn sync_name(&self, registry: &Registry, name: &str) -> Result<bool> {
        let (found, counter) = self.fetch(name)?;
        let Some((bytes, version)) = found else {
            if registry.forget_synced(name, || self.newer(name, counter)) {
                tracing::info!(
                    robot = name,
                    version = counter,
                    "shared store: deleted elsewhere; removed here"
                );
            }
            return Ok(false);
        };
        let m = match decode(&bytes, name) {
            Ok(m) => m,
            Err(why) => {
                tracing::warn!(robot = name, store = %self.url, "shared store: skipped: the record of `{name}` cannot be read: {why}");
                return Ok(false);
            }
        };
        let entry = match prepare_stored(self.max_model_bytes, &m) {
            Ok(e) => e,
            Err(e) => {
                tracing::warn!(robot = name, id = %m.id, store = %self.url, "shared store: skipped: `{name}` (id {}) does not load: {e}", m.id);
                return Ok(false);
            }
        };
        let id = entry.id.clone();
        match registry.apply_synced(entry, || self.newer(name, version)) {
            Synced::Applied => {
                tracing::info!(robot = name, id = %id, version, "shared store: cached a model changed elsewhere")
            }
            Synced::Current => {}
            Synced::Refused(why) => {
                tracing::warn!(robot = name, id = %id, "shared store: skipped: {why}")
            }
        }
        Ok(true)
    }

    /// Brings the names the store has under content id `id` to the store's state
    /// (blocking), for a request naming a robot by an id this replica does not hold.
    pub fn sync_id(&self, registry: &Registry, id: &str) -> Result<()> {
        let names: BTreeSet<String> = self.with(&format!("cannot look id `{id}` up"), |c| {
            redis::cmd("SMEMBERS")
                .arg(format!("{}{id}", id_prefix()))
                .query(c)
        })?;
        for name in names {
            self.sync_name(registry, &name)?;
        }
        Ok(())
    }

    /// Brings every uploaded model of the cache to the store's state.
    pub fn sync_all(&self, registry: &Registry) -> Result<()> {
        let (counter, names): (Option<u64>, BTreeSet<String>) =
            self.with("cannot list the models", |c| {
                redis::pipe()
                    .atomic()
                    .get(version_key())
                    .smembers(names_key())
                    .query(c)
            })?;
        let counter = counter.unwrap_or(0);
        for name in &names {
            self.sync_name(registry, name)?;
        }
        for e in registry.list() {
            if !e.bundled && !names.contains(&e.name) {
                registry.forget_synced(&e.name, || self.newer(&e.name, counter));
            }
        }
        self.seen.fetch_max(counter, Ordering::SeqCst);
        self.set_health(true, "");
        Ok(())
    }

    /// The counter now (a cheap check that the store answers).
    fn counter(&self) -> Result<u64> {
        let v: Option<u64> = self.with("cannot read the version", |c| {
            redis::cmd("GET").arg(version_key()).query(c)
        })?;
        Ok(v.unwrap_or(0))
    }
}

impl ModelStore for RedisStore {
    fn describe(&self) -> String {
        format!("shared store {}", self.url)
    }

    fn put(&self, model: &StoredModel) -> Result<()> {
        let v: u64 = self
            .with(
                &format!("cannot write `{}` (the upload was not applied)", model.name),
                |c| {
                    redis::Script::new(PUT)
                        .key(key(&model.name))
                        .key(names_key())
                        .key(version_key())
                        .arg(encode(model))
                        .arg(&model.name)
                        .arg(channel())
                        .arg(&model.id)
                        .arg(id_prefix())
                        .invoke(c)
                },
            )
            .map_err(not_applied)?;
        self.note_applied(&model.name, v);
        Ok(())
    }

    fn remove(&self, name: &str) -> Result<()> {
        let v: u64 = self
            .with(
                &format!("cannot delete `{name}` (it was not deleted)"),
                |c| {
                    redis::Script::new(REMOVE)
                        .key(key(name))
                        .key(names_key())
                        .key(version_key())
                        .arg(name)
                        .arg(channel())
                        .arg(id_prefix())
                        .invoke(c)
                },
            )
            .map_err(not_applied)?;
        self.note_applied(name, v);
        Ok(())
    }

    fn load(&self) -> Result<Loaded> {
        let names: BTreeSet<String> = self.with("cannot list the models", |c| {
            redis::cmd("SMEMBERS").arg(names_key()).query(c)
        })?;
        let mut out = Loaded::default();
        for name in names {
            if let (Some((bytes, _)), _) = self.fetch(&name)? {
                match decode(&bytes, &name) {
                    Ok(m) => out.models.push((key(&name), m)),
                    Err(why) => out.problems.push((key(&name), why)),
                }
            }
        }
        Ok(out)
    }
}

/// A timeout may come after the script ran: say the change may be there.
fn not_applied(e: Error) -> Error {
    match e {
        Error::StoreUnavailable { message } if message.contains("timed out") => {
            Error::StoreUnavailable {
                message: format!(
                    "{message} (the answer did not come: the change was not applied here, \
                     but may be in the store)"
                ),
            }
        }
        e => e,
    }
}

/// The subscriber: keeps the cache of `registry` in step with the store until the
/// process ends (see the module documentation). Never returns.
pub async fn run_sync(store: Arc<RedisStore>, registry: Arc<Registry>) {
    use futures::StreamExt;
    let mut backoff = Duration::from_millis(100);
    loop {
        let sub = async {
            let mut ps = store.client().get_async_pubsub().await?;
            ps.subscribe(channel()).await?;
            redis::RedisResult::Ok(ps)
        };
        match tokio::time::timeout(CONNECT_TIMEOUT + IO_TIMEOUT, sub).await {
            Ok(Ok(ps)) => {
                // Subscribed first, then a full resynchronisation: no change falls in
                // between.
                let (s, r) = (store.clone(), registry.clone());
                match tokio::task::spawn_blocking(move || s.sync_all(&r)).await {
                    Ok(Ok(())) => {
                        backoff = Duration::from_millis(100);
                        let mut messages = ps.into_on_message();
                        let mut tick = tokio::time::interval(POLL);
                        loop {
                            tokio::select! {
                                m = messages.next() => {
                                    let Some(m) = m else {
                                        store.set_health(false, "the subscription was closed");
                                        break;
                                    };
                                    let payload: String = m.get_payload().unwrap_or_default();
                                    let Some(name) = payload.splitn(3, ' ').nth(2).map(str::to_string) else {
                                        continue;
                                    };
                                    let (s, r) = (store.clone(), registry.clone());
                                    let _ = tokio::task::spawn_blocking(move || {
                                        if let Err(e) = s.sync_name(&r, &name) {
                                            tracing::warn!("shared store: {e}");
                                        }
                                    }).await;
                                }
                                _ = tick.tick() => {
                                    let (s, r) = (store.clone(), registry.clone());
                                    let ok = tokio::task::spawn_blocking(move || {
                                        let now = s.counter()?;
                                        if now != s.seen.load(Ordering::SeqCst) {
                                            s.sync_all(&r)?;
                                        } else {
                                            s.set_health(true, "");
                                        }
                                        Result::<()>::Ok(())
                                    }).await;
                                    if !matches!(ok, Ok(Ok(()))) {
                                        break;
                                    }
                                }
                            }
                        }
                    }
                    Ok(Err(e)) => store.set_health(false, &e.to_string()),
                    Err(e) => store.set_health(false, &e.to_string()),
                }
            }
            Ok(Err(e)) => store.set_health(false, &format!("cannot subscribe: {e}")),
            Err(_) => store.set_health(false, "cannot subscribe: timed out"),
        }
        tokio::time::sleep(backoff).await;
        backoff = (backoff * 2).min(MAX_BACKOFF);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_are_checked_and_passwords_hidden() {
        assert!(RedisStore::open("redis://127.0.0.1:6379/0", 1).is_ok());
        let e = RedisStore::open("http://x", 1).expect_err("not redis");
        assert!(e.to_string().contains("only redis://"), "{e}");
        let e = RedisStore::open("redis://:secret@host:notaport/0", 1).expect_err("bad port");
        assert!(!e.to_string().contains("secret"), "{e}");
        assert_eq!(redact("redis://:pw@h:1/0"), "redis://…@h:1/0");
    }
}
