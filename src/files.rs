//! The files btc reads and writes. Reads are bounded: regular files only (a FIFO, a device or a
//! folder could block for ever or never end), each kind of file at most its [`Kind::cap`] bytes,
//! read without allocating past the cap; every error names the file. Writes are atomic: a file
//! is written beside its destination and renamed over it when whole.

use std::io::Read;
use std::path::Path;

/// What a file is, and so how large it may be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A `.bts` source.
    Source,
    /// A scenario (`.ron`): a few hundred bytes.
    Scenario,
    /// A policy (`.btp`): a header line and the weights of two small networks.
    Policy,
    /// A training checkpoint: a policy's weights three times over (weights and Adam's two moments)
    /// and the learner's state.
    Checkpoint,
    /// A training log (`.csv`): a row per rollout.
    Log,
    /// A training lock: a few lines.
    Lock,
}

impl Kind {
    /// The most bytes a file of this kind may hold.
    pub const fn cap(self) -> u64 {
        match self {
            Kind::Source => 16 << 20,
            Kind::Scenario => 1 << 20,
            Kind::Policy => 64 << 20,
            Kind::Checkpoint => 256 << 20,
            Kind::Log => 64 << 20,
            Kind::Lock => 4 << 10,
        }
    }

    fn what(self) -> &'static str {
        match self {
            Kind::Source => "a source file",
            Kind::Scenario => "a scenario",
            Kind::Policy => "a policy",
            Kind::Checkpoint => "a checkpoint",
            Kind::Log => "a training log",
            Kind::Lock => "a lock file",
        }
    }
}

/// Why a file could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// There is nothing at the path (a file that may be absent is not an error to its reader).
    NotFound(std::io::Error),
    /// A FIFO, a device, a socket or a folder.
    NotRegular(&'static str),
    /// More than the kind's cap.
    TooLarge(u64),
    Io(std::io::Error),
}

impl ReadError {
    /// The reason alone, without the file's name (for readers that say it their own way).
    pub fn reason(&self) -> String {
        match self {
            ReadError::NotFound(e) => e.to_string(),
            ReadError::NotRegular(what) => format!("not a regular file ({what})"),
            ReadError::TooLarge(cap) => format!("larger than {cap} bytes"),
            ReadError::Io(e) => e.to_string(),
        }
    }
}

/// The bytes of the file at `path`, a `kind` of file; errors name the file.
pub fn read(path: &Path, kind: Kind) -> Result<Vec<u8>, String> {
    read_raw(path, kind).map_err(|e| describe(path, kind, &e))
}

/// As [`read`], with `None` where there is no file.
pub fn read_if_there(path: &Path, kind: Kind) -> Result<Option<Vec<u8>>, String> {
    match read_raw(path, kind) {
        Ok(b) => Ok(Some(b)),
        Err(ReadError::NotFound(_)) => Ok(None),
        Err(e) => Err(describe(path, kind, &e)),
    }
}

/// What [`read`] says of an error.
pub fn describe(path: &Path, kind: Kind, e: &ReadError) -> String {
    match e {
        ReadError::TooLarge(cap) => format!(
            "cannot read `{}`: larger than {cap} bytes, more than {} can be",
            path.display(),
            kind.what()
        ),
        e => format!("cannot read `{}`: {}", path.display(), e.reason()),
    }
}

/// The bytes of the file at `path`, or why not.
pub fn read_raw(path: &Path, kind: Kind) -> Result<Vec<u8>, ReadError> {
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => ReadError::NotFound(e),
        _ => ReadError::Io(e),
    })?;
    if !meta.is_file() {
        return Err(ReadError::NotRegular(file_type(&meta)));
    }
    let cap = kind.cap();
    if meta.len() > cap {
        return Err(ReadError::TooLarge(cap));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // The file may have grown since its size was read: never past the cap.
    std::fs::File::open(path)
        .and_then(|f| f.take(cap + 1).read_to_end(&mut bytes))
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > cap {
        return Err(ReadError::TooLarge(cap));
    }
    Ok(bytes)
}

fn file_type(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if meta.is_dir() {
        "a folder"
    } else {
        "not a plain file"
    }
}

/// Writes a file atomically: readers see the old contents or the new, never a half-written file.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

/// A file written beside its destination and renamed over it on [`AtomicFile::commit`]; dropped
/// uncommitted, it is removed and the destination left as it was.
pub struct AtomicFile {
    tmp: std::path::PathBuf,
    dest: std::path::PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
}

impl AtomicFile {
    pub fn create(dest: &Path) -> std::io::Result<AtomicFile> {
        let dir = dest
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
        let file = std::fs::File::create(&tmp)?;
        Ok(AtomicFile {
            tmp,
            dest: dest.to_path_buf(),
            file: Some(std::io::BufWriter::new(file)),
        })
    }

    /// Flushes, syncs and renames the file over its destination.
    pub fn commit(mut self) -> std::io::Result<()> {
        let file = self.file.take().expect("committed once");
        let f = file.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&self.tmp, &self.dest)
    }
}

impl std::io::Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.as_mut().expect("not committed").write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().expect("not committed").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
