//! The remote tier of the stage cache: a server that speaks the HTTP cache protocol of Bazel
//! and Buck2 (bazel-remote, BuildBuddy, nginx with WebDAV), shared by the machines of a build
//! farm.
//!
//! An entry's bytes (the local cache's file: a BLAKE3 hash, then the bincode payload) are
//! stored content-addressed at `/cas/<SHA-256 of the bytes>`, and the stage key maps to that
//! digest at `/ac/<SHA-256 of the key>` (the body: the digest in hex). A read checks the bytes
//! against the digest, so a corrupted or truncated entry is a miss, recomputed.
//!
//! The remote never breaks a bake: the first failure (no connection, a timeout, an error
//! status, wrong bytes) turns the remote off for the rest of the run, which then goes on from
//! the local cache and computation, with the same bytes; the failure is kept for the report.
//! Headers (authentication) are sent with every request and never printed.

use crate::BakeError;
use sha2::{Digest, Sha256};
use std::path::Path;
use std::sync::Mutex;
use std::time::Duration;

/// How long one request may take, by default (`--remote-timeout`).
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(10);

/// The largest entry read back: a 10M-vertex mesh's field is about 400 MB.
const MAX_ENTRY_BYTES: u64 = 2 << 30;

/// A remote cache at `url` (its `/ac/` and `/cas/` below it).
pub struct RemoteCache {
    url: String,
    headers: Vec<(String, String)>,
    timeout: Duration,
    agent: ureq::Agent,
    state: Mutex<State>,
}

/// What a run did with the remote, for the report.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct RemoteStats {
    pub url: String,
    /// Entries read from the remote.
    pub hits: u64,
    /// Keys the remote did not have.
    pub misses: u64,
    /// Entries written to it.
    pub writes: u64,
    /// Why the remote was turned off, if it was (the first failure of the run).
    pub failure: Option<String>,
}

#[derive(Debug, Default)]
struct State {
    stats: RemoteStats,
    off: bool,
}

impl std::fmt::Debug for RemoteCache {
    // Headers carry credentials: never printed.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RemoteCache")
            .field("url", &self.url)
            .field("headers", &self.headers.len())
            .finish()
    }
}

enum Fetched {
    Found(Vec<u8>),
    Missing,
}

impl RemoteCache {
    /// A remote at `url` (http or https), sending `headers` with each request, each request
    /// given up after `timeout`.
    pub fn new(
        url: &str,
        headers: Vec<(String, String)>,
        timeout: Duration,
    ) -> Result<Self, BakeError> {
        if !(url.starts_with("http://") || url.starts_with("https://")) {
            return Err(BakeError::Usage(format!(
                "remote cache {url:?}: an http:// or https:// URL expected"
            )));
        }
        let agent = ureq::Agent::config_builder()
            .timeout_global(Some(timeout))
            .http_status_as_error(false)
            .build()
            .into();
        let url = url.trim_end_matches('/').to_owned();
        let state = State {
            stats: RemoteStats {
                url: url.clone(),
                ..RemoteStats::default()
            },
            off: false,
        };
        Ok(RemoteCache {
            url,
            headers,
            timeout,
            agent,
            state: Mutex::new(state),
        })
    }

    pub fn stats(&self) -> RemoteStats {
        self.lock().stats.clone()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn is_off(&self) -> bool {
        self.lock().off
    }

    /// Turns the remote off for the rest of the run, keeping the first reason.
    fn fail(&self, what: String) {
        let mut state = self.lock();
        if !state.off {
            state.off = true;
            state.stats.failure = Some(what);
        }
    }

    /// The entry stored under `key` (the stage key's bytes), checked against its digest; `None`
    /// when the remote does not have it or is off.
    pub fn get(&self, key: &[u8]) -> Option<Vec<u8>> {
        if self.is_off() {
            return None;
        }
        let found = self.fetch_entry(key);
        let mut state = self.lock();
        match found {
            Ok(Some(bytes)) if !state.off => {
                state.stats.hits += 1;
                Some(bytes)
            }
            Ok(_) => {
                state.stats.misses += 1;
                None
            }
            Err(what) => {
                drop(state);
                self.fail(what);
                None
            }
        }
    }

    fn fetch_entry(&self, key: &[u8]) -> Result<Option<Vec<u8>>, String> {
        let digest = match self.fetch(&action_path(key), 64)? {
            Fetched::Found(body) => body,
            Fetched::Missing => return Ok(None),
        };
        let digest = std::str::from_utf8(&digest)
            .ok()
            .map(str::trim)
            .filter(|d| d.len() == 64 && d.bytes().all(|b| b.is_ascii_hexdigit()))
            .ok_or_else(|| format!("{}: not a SHA-256 digest", self.at(&action_path(key))))?
            .to_ascii_lowercase();
        let path = format!("cas/{digest}");
        match self.fetch(&path, MAX_ENTRY_BYTES)? {
            Fetched::Found(bytes) if hex(&Sha256::digest(&bytes)) == digest => Ok(Some(bytes)),
            Fetched::Found(_) => Err(format!(
                "{}: the bytes do not have their digest (a corrupted entry)",
                self.at(&path)
            )),
            // An action entry whose content is gone (evicted): a miss.
            Fetched::Missing => Ok(None),
        }
    }

    /// Stores `bytes` under `key`: the content first, then the key's mapping to it.
    pub fn put(&self, key: &[u8], bytes: &[u8]) {
        if self.is_off() {
            return;
        }
        let digest = hex(&Sha256::digest(bytes));
        let stored = self
            .store(&format!("cas/{digest}"), bytes)
            .and_then(|()| self.store(&action_path(key), digest.as_bytes()));
        match stored {
            Ok(()) => self.lock().stats.writes += 1,
            Err(what) => self.fail(what),
        }
    }

    fn describe(&self, e: ureq::Error) -> String {
        match e {
            ureq::Error::Timeout(_) => format!("timed out after {:?}", self.timeout),
            e => e.to_string(),
        }
    }

    fn at(&self, path: &str) -> String {
        format!("{}/{path}", self.url)
    }

    fn fetch(&self, path: &str, limit: u64) -> Result<Fetched, String> {
        let url = self.at(path);
        let mut request = self.agent.get(&url);
        for (name, value) in &self.headers {
            request = request.header(name, value);
        }
        let mut response = request
            .call()
            .map_err(|e| format!("GET {url}: {}", self.describe(e)))?;
        match response.status().as_u16() {
            200 => response
                .body_mut()
                .with_config()
                .limit(limit)
                .read_to_vec()
                .map(Fetched::Found)
                .map_err(|e| format!("GET {url}: {}", self.describe(e))),
            404 => Ok(Fetched::Missing),
            status => Err(format!("GET {url}: HTTP status {status}")),
        }
    }

    fn store(&self, path: &str, bytes: &[u8]) -> Result<(), String> {
        let url = self.at(path);
        let mut request = self.agent.put(&url);
        for (name, value) in &self.headers {
            request = request.header(name, value);
        }
        let response = request
            .send(bytes)
            .map_err(|e| format!("PUT {url}: {}", self.describe(e)))?;
        match response.status().as_u16() {
            200..=299 => Ok(()),
            status => Err(format!("PUT {url}: HTTP status {status}")),
        }
    }
}

/// `/ac/<SHA-256 of the stage key>`: the key's bytes are a BLAKE3 hash already; the protocol
/// names action entries by SHA-256.
fn action_path(key: &[u8]) -> String {
    format!("ac/{}", hex(&Sha256::digest(key)))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Headers from a file of `Name: value` lines (blank lines and `#` comments skipped), as for
/// `--remote-header-file`; errors name the file and line, never the value.
pub fn read_header_file(path: &Path) -> Result<Vec<(String, String)>, BakeError> {
    let text = std::fs::read_to_string(path).map_err(|e| BakeError::input(path, e.to_string()))?;
    parse_headers(&text).map_err(|line| {
        BakeError::input(
            path,
            format!("line {line}: a `Name: value` header expected"),
        )
    })
}

/// Headers from `Name: value` lines; `Err(line number)` for a line that is not one.
pub fn parse_headers(text: &str) -> Result<Vec<(String, String)>, usize> {
    let mut headers = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (name, value) = line.split_once(':').ok_or(i + 1)?;
        let name = name.trim();
        let valid = !name.is_empty()
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b"-_".contains(&b));
        if !valid {
            return Err(i + 1);
        }
        headers.push((name.to_owned(), value.trim().to_owned()));
    }
    Ok(headers)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_lines_are_parsed_and_bad_ones_named_by_line() {
        let text = "# a token\nAuthorization: Bearer abc:def\n\nX-Team : pencils \n";
        assert_eq!(
            parse_headers(text).unwrap(),
            vec![
                ("Authorization".to_owned(), "Bearer abc:def".to_owned()),
                ("X-Team".to_owned(), "pencils".to_owned()),
            ]
        );
        assert_eq!(parse_headers("Good: 1\nno colon here\n"), Err(2));
        assert_eq!(parse_headers("Bad name: 1\n"), Err(1));
    }

    #[test]
    fn paths_follow_the_protocol() {
        // SHA-256 of the empty string.
        assert_eq!(
            action_path(b""),
            "ac/e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    #[test]
    fn a_remote_that_is_not_there_turns_itself_off_at_the_first_request() {
        // Port 1 (tcpmux): closed on a loopback, and never an ephemeral port of a test.
        let remote =
            RemoteCache::new("http://127.0.0.1:1", Vec::new(), Duration::from_secs(2)).unwrap();
        assert_eq!(remote.get(b"key"), None);
        remote.put(b"key", b"bytes");
        assert_eq!(remote.get(b"key"), None);
        let stats = remote.stats();
        assert_eq!((stats.hits, stats.misses, stats.writes), (0, 0, 0));
        assert!(
            stats.failure.unwrap().contains("GET"),
            "the first failure is kept"
        );
    }
}
