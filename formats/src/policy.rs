//! What a file may make the tools read. One policy for every file that another file names (glTF
//! buffers and images in the bake, sidecar TAMs in the runtime), and limits on everything a file
//! declares, so that an untrusted upload can neither read the machine's files into an output nor
//! make either side allocate gigabytes.
//!
//! - A referenced file is a relative URI that stays inside the folder of the file naming it, or
//!   under [`ReadPolicy::asset_root`] when the caller widens it. Absolute paths, schemes
//!   (`file:`, `http:`), `..` that climbs out, and symbolic links that lead out are refused.
//! - Only regular files are read (no devices, FIFOs, sockets, directories), and at most a
//!   bounded number of bytes.

use crate::{DataError, FormatError};
use std::io::{Read, Seek};
use std::path::{Path, PathBuf};

const MIB: u64 = 1 << 20;

/// Upper bounds on what one file may declare, checked before anything of that size is allocated.
/// The defaults hold real CAD assemblies and 10M-vertex scans with room to spare.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Bytes of one file the user names (a GLB, a glTF, an OBJ, a PLY, a baked asset) and of one
    /// glTF buffer. Default 4 GiB.
    pub max_file_bytes: u64,
    /// Bytes of one image or KTX2 file that another file names. Default 256 MiB.
    pub max_image_bytes: u64,
    /// Elements (vertices, indices, faces) of one accessor or one PLY element. Default 200M.
    pub max_elements: u64,
    /// Nodes of one glTF document. Default 1M.
    pub max_nodes: u64,
    /// Meshes of one glTF document, and primitives of all of them together. Default 1M.
    pub max_meshes: u64,
    /// Accessors of one glTF document. Default 4M.
    pub max_accessors: u64,
    /// Images (and buffers) of one glTF document. Default 100k.
    pub max_images: u64,
    /// Width and height of one KTX2 texture. Default 16384.
    pub max_texture_size: u32,
    /// Array layers of one KTX2 texture. Default 256.
    pub max_texture_layers: u32,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_file_bytes: 4096 * MIB,
            max_image_bytes: 256 * MIB,
            max_elements: 200_000_000,
            max_nodes: 1_000_000,
            max_meshes: 1_000_000,
            max_accessors: 4_000_000,
            max_images: 100_000,
            max_texture_size: 16384,
            max_texture_layers: 256,
        }
    }
}

impl Limits {
    /// `count` of `what` against `limit`, with the key that raises it in the message.
    pub fn check(what: &str, count: u64, limit: u64, key: &str) -> Result<(), DataError> {
        if count > limit {
            return Err(DataError::new(format!(
                "{what}: {count} is over the limit of {limit} ({key}; raise it if the file is trusted)"
            )));
        }
        Ok(())
    }
}

/// Where referenced files may be read from, and the [`Limits`] of what files declare.
/// The default is the safe one: each file's own folder, default limits.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadPolicy {
    /// A folder that referenced files may lie anywhere under, besides the folder of the file
    /// naming them (for shared buffers or TAMs kept above the models). `None`: only that folder.
    pub asset_root: Option<PathBuf>,
    pub limits: Limits,
}

impl ReadPolicy {
    /// The default policy, widened to `dir`.
    pub fn with_asset_root(dir: impl Into<PathBuf>) -> Self {
        ReadPolicy {
            asset_root: Some(dir.into()),
            limits: Limits::default(),
        }
    }

    /// Resolves `uri`, which `naming_file` names, to the file it may read, or says which rule
    /// refuses it. `what` ("buffer 0", "image 3", "TAM") names the reference in errors.
    pub fn resolve(
        &self,
        what: &str,
        uri: &str,
        naming_file: &Path,
    ) -> Result<PathBuf, FormatError> {
        let refuse = |rule: String| FormatError::Refused {
            path: naming_file.to_owned(),
            what: what.to_owned(),
            uri: uri.to_owned(),
            rule,
        };
        let relative =
            relative_path(uri).map_err(|problem| refuse(self.rule(problem, naming_file)))?;
        let folder = canonical_folder(naming_file).map_err(|e| FormatError::io(naming_file, e))?;
        let root = match &self.asset_root {
            Some(dir) => Some(dir.canonicalize().map_err(|e| FormatError::Invalid {
                path: dir.clone(),
                message: format!("the asset root cannot be used: {e}"),
            })?),
            None => None,
        };
        let allowed =
            |p: &Path| p.starts_with(&folder) || root.as_ref().is_some_and(|r| p.starts_with(r));

        // `..` is resolved by hand against the canonical folder (which has no links in it), so
        // the check below sees where the path really points before anything is opened.
        let mut lexical = folder.clone();
        for part in relative.split('/') {
            match part {
                "" | "." => {}
                ".." => {
                    lexical.pop();
                }
                name => lexical.push(name),
            }
        }
        if !allowed(&lexical) {
            return Err(refuse(
                self.rule("it leaves the folder".into(), naming_file),
            ));
        }
        let target = lexical.canonicalize().map_err(|e| FormatError::Invalid {
            path: naming_file.to_owned(),
            message: format!(
                "{what}: cannot read referenced file {}: {e}",
                lexical.display()
            ),
        })?;
        if !allowed(&target) {
            return Err(refuse(self.rule(
                format!(
                    "it is a symbolic link to {}, outside the folder",
                    target.display()
                ),
                naming_file,
            )));
        }
        Ok(target)
    }

    /// Reads the file `uri` names, at most `max_bytes` of it (more is an error).
    pub fn read_referenced(
        &self,
        what: &str,
        uri: &str,
        naming_file: &Path,
        max_bytes: u64,
    ) -> Result<Vec<u8>, FormatError> {
        let file = self.resolve(what, uri, naming_file)?;
        read_regular_file(&file, max_bytes).map_err(|e| match e {
            FormatError::Invalid { message, .. } => FormatError::Invalid {
                path: naming_file.to_owned(),
                message: format!("{what} ({}): {message}", file.display()),
            },
            other => other,
        })
    }

    fn rule(&self, problem: String, naming_file: &Path) -> String {
        let folder = canonical_folder(naming_file).unwrap_or_else(|_| PathBuf::from("."));
        let widened = match &self.asset_root {
            Some(root) => format!(" or under the asset root {}", root.display()),
            None => " (an asset root widens this: --asset-root)".to_owned(),
        };
        format!(
            "{problem}; a referenced file must be a relative URI inside {}{widened}",
            folder.display()
        )
    }
}

/// The percent-decoded relative path of `uri`, or what makes it unacceptable.
fn relative_path(uri: &str) -> Result<String, String> {
    let scheme = uri.split_once(':').is_some_and(|(s, _)| {
        s.starts_with(|c: char| c.is_ascii_alphabetic())
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
    });
    if scheme {
        return Err("a URL with a scheme is not a relative path".into());
    }
    let decoded = percent_decode(uri).ok_or("it does not percent-decode to UTF-8 text")?;
    if decoded.is_empty() {
        return Err("it is empty".into());
    }
    if decoded.starts_with('/') {
        return Err("it is an absolute path".into());
    }
    if let Some(c) = decoded
        .chars()
        .find(|&c| c == '\\' || c == ':' || c == '\0')
    {
        return Err(format!(
            "it holds {c:?} (URIs separate folders with '/'; ':' would name a scheme or a drive)"
        ));
    }
    Ok(decoded)
}

/// Percent-decoding (`%20`, `%2e%2e%2f`); `None` when the bytes are not UTF-8.
pub(crate) fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(value)) => {
                out.push(value);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}

/// The folder of `file`, without links.
fn canonical_folder(file: &Path) -> std::io::Result<PathBuf> {
    match file.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.canonicalize(),
        _ => Path::new(".").canonicalize(),
    }
}

/// Reads `path` if it is a regular file of at most `max_bytes`. Devices, FIFOs, sockets and
/// directories are refused without blocking: the file is opened non-blocking and checked
/// through the open handle, so it cannot be swapped between the check and the read.
pub fn read_regular_file(path: &Path, max_bytes: u64) -> Result<Vec<u8>, FormatError> {
    let (mut file, len) = open_regular(path)?;
    if len > max_bytes {
        return Err(FormatError::invalid(
            path,
            format!(
                "the file is {len} bytes, over the limit of {max_bytes} (max_file_bytes / max_image_bytes; raise it if the file is trusted)"
            ),
        ));
    }
    // The size read is the size checked: a file that changes while it is read is an error.
    let changed = || {
        FormatError::invalid(
            path,
            "the file changed while it was read; read it again once it is written",
        )
    };
    let bytes = crate::large::read_exactly(&file, len as usize).map_err(|e| match e.kind() {
        std::io::ErrorKind::UnexpectedEof => changed(),
        _ => FormatError::io(path, e),
    })?;
    let grew = file
        .seek(std::io::SeekFrom::Start(len))
        .and_then(|_| file.read(&mut [0]))
        .map_err(|e| FormatError::io(path, e))?;
    if grew != 0 {
        return Err(changed());
    }
    Ok(bytes)
}

/// Reads exactly the first `len` bytes of the regular file `path` (a glTF buffer reads its
/// `byteLength`, however large the file); a shorter file is an error.
pub fn read_regular_prefix(path: &Path, len: u64) -> Result<Vec<u8>, FormatError> {
    let (file, size) = open_regular(path)?;
    if size < len {
        return Err(FormatError::invalid(
            path,
            format!("truncated: {len} bytes declared, the file has {size}"),
        ));
    }
    let mut bytes = crate::large::vec_with_capacity(len as usize);
    file.take(len)
        .read_to_end(&mut bytes)
        .map_err(|e| FormatError::io(path, e))?;
    if (bytes.len() as u64) < len {
        return Err(FormatError::invalid(
            path,
            format!("truncated: {len} bytes declared, {} read", bytes.len()),
        ));
    }
    Ok(bytes)
}

fn open_regular(path: &Path) -> Result<(std::fs::File, u64), FormatError> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // Opening a FIFO for reading would otherwise wait for a writer forever.
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(|e| FormatError::io(path, e))?;
    let meta = file.metadata().map_err(|e| FormatError::io(path, e))?;
    if !meta.is_file() {
        return Err(FormatError::invalid(
            path,
            format!(
                "not a regular file ({}); only regular files are read",
                kind_of(&meta)
            ),
        ));
    }
    Ok((file, meta.len()))
}

fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
    }
    if meta.is_dir() {
        "a directory"
    } else {
        "not a plain file"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let models = dir.path().join("models");
        std::fs::create_dir_all(models.join("sub")).unwrap();
        std::fs::write(models.join("a b.bin"), b"inside").unwrap();
        std::fs::write(models.join("sub/c.bin"), b"below").unwrap();
        std::fs::write(dir.path().join("outside.bin"), b"secret").unwrap();
        let naming = models.join("model.gltf");
        (dir, naming)
    }

    fn refused(policy: &ReadPolicy, uri: &str, naming: &Path) -> String {
        match policy.resolve("buffer 0", uri, naming) {
            Err(e @ FormatError::Refused { .. }) => e.to_string(),
            other => panic!("{uri}: expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn relative_uris_inside_the_folder_resolve() {
        let (_dir, naming) = setup();
        let policy = ReadPolicy::default();
        for uri in ["a%20b.bin", "./a b.bin", "sub/c.bin", "sub/../sub/c.bin"] {
            let path = policy.resolve("buffer 0", uri, &naming).unwrap();
            assert!(
                path.ends_with("models/a b.bin") || path.ends_with("models/sub/c.bin"),
                "{uri}"
            );
        }
    }

    #[test]
    fn escapes_are_refused_with_the_uri_and_the_rule() {
        let (dir, naming) = setup();
        let policy = ReadPolicy::default();
        for uri in [
            "/etc/passwd",
            "file:///etc/passwd",
            "FILE:/etc/passwd",
            "https://example.invalid/x.bin",
            "../outside.bin",
            "sub/../../outside.bin",
            "%2e%2e%2foutside.bin",
            "..%2Foutside.bin",
            "%2Fetc%2Fpasswd",
            "..\\outside.bin",
            "C:/Windows/win.ini",
            "",
        ] {
            let message = refused(&policy, uri, &naming);
            assert!(
                message.contains("model.gltf") && message.contains(&format!("{uri:?}")),
                "{message}"
            );
            assert!(
                message.contains("must be a relative URI inside"),
                "{message}"
            );
        }
        // The same climb is fine under a wider root.
        let wide = ReadPolicy::with_asset_root(dir.path());
        assert!(wide.resolve("buffer 0", "../outside.bin", &naming).is_ok());
        assert!(wide
            .resolve("buffer 0", "../../outside.bin", &naming)
            .is_err());
    }

    #[cfg(unix)]
    #[test]
    fn symbolic_links_that_lead_outside_are_refused() {
        let (dir, naming) = setup();
        let models = naming.parent().unwrap();
        std::os::unix::fs::symlink(dir.path().join("outside.bin"), models.join("link.bin"))
            .unwrap();
        std::os::unix::fs::symlink(models.join("a b.bin"), models.join("inner.bin")).unwrap();
        let message = refused(&ReadPolicy::default(), "link.bin", &naming);
        assert!(message.contains("symbolic link"), "{message}");
        assert!(ReadPolicy::default()
            .resolve("buffer 0", "inner.bin", &naming)
            .is_ok());
    }

    #[cfg(unix)]
    #[test]
    fn only_regular_files_are_read_and_reads_are_bounded() {
        let err = read_regular_file(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(err.to_string().contains("a device"), "{err}");
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        let status = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(status.success());
        // Would block forever if it were opened for a blocking read.
        let err = read_regular_file(&fifo, 1 << 20).unwrap_err();
        assert!(err.to_string().contains("a FIFO"), "{err}");
        let err = read_regular_file(dir.path(), 1 << 20).unwrap_err();
        assert!(err.to_string().contains("a directory"), "{err}");

        let file = dir.path().join("ten.bin");
        std::fs::write(&file, [7u8; 10]).unwrap();
        assert_eq!(read_regular_prefix(&file, 4).unwrap(), [7u8; 4]);
        assert!(read_regular_prefix(&file, 11)
            .unwrap_err()
            .to_string()
            .contains("truncated"));
        assert_eq!(read_regular_file(&file, 10).unwrap().len(), 10);
        assert!(read_regular_file(&file, 9)
            .unwrap_err()
            .to_string()
            .contains("over the limit"));
    }
}
