//! The outputs of one command, checked before any work and put in place together.
//!
//! [`Outputs::claim`] checks a path when the command starts: not one of its inputs, not
//! another of its outputs, in a folder that exists and can be written. [`Outputs::write`]
//! writes to a temporary sibling of the final file (of a symbolic link's target: the link
//! stays). [`Outputs::commit`] renames every temporary into place once all were written; a
//! command that fails before that leaves every earlier file as it was (dropping the set removes
//! the temporaries). An existing device or FIFO (`/dev/null`, a named pipe) or an open
//! descriptor (`/dev/fd/N`) is written in place at the commit instead, `/dev/stderr` through
//! this process's standard error, and `-` or `/dev/stdout` stand for standard output: their bytes
//! are returned by the commit for the caller to print. A path reserved as the command's work
//! folder is no output.

use std::collections::BTreeSet;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Why an output cannot be written.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OutputError {
    /// The output is one of the command's inputs.
    #[error("{}: is also an input of this command; choose another output", .0.display())]
    IsInput(PathBuf),
    /// Two outputs of one command on the same file.
    #[error("{}: given for two outputs of this command", .0.display())]
    Duplicate(PathBuf),
    /// `-` where only a file will do.
    #[error("-: standard output is only for text outputs (.seg, JSON)")]
    NoStdout,
    /// Standard output was closed when the command started (`>&-`).
    #[error("{}: standard output is closed; nothing could be written", .0.display())]
    StdoutClosed(PathBuf),
    /// The folder does not exist.
    #[error("{}: folder {} does not exist", .0.display(), .1.display())]
    NoFolder(PathBuf, PathBuf),
    /// The path is a folder.
    #[error("{}: is a folder", .0.display())]
    IsFolder(PathBuf),
    /// The operating system refused.
    #[error("{}: cannot write: {}", .0.display(), .1)]
    Io(PathBuf, String),
    /// The output is the command's work folder.
    #[error("{}: is the work folder of this command; choose another output", .0.display())]
    IsWorkFolder(PathBuf),
    /// Written to a path that was not claimed (a bug in the caller).
    #[error("{}: not claimed as an output", .0.display())]
    NotClaimed(PathBuf),
}

#[derive(Debug)]
enum Target {
    /// A regular file (new or replaced) at this resolved path.
    File(PathBuf),
    /// An existing device, FIFO or socket, or an open descriptor (`/dev/fd/N`): written in
    /// place at the commit, appended (never truncated).
    Special(PathBuf),
    /// Standard output (`-`, `/dev/stdout`, `/dev/fd/1`): its bytes are the commit's result.
    Stdout,
    /// Standard error (`/dev/stderr`, `/dev/fd/2`): written through this process's own handle.
    Stderr,
}

impl Target {
    /// Written in place rather than replaced, so naming it twice is no conflict.
    fn is_stream(&self) -> bool {
        !matches!(self, Self::File(_))
    }
}

/// The target of a path that names one of this process's open descriptors: standard output
/// and standard error by their usual names, other descriptors in place. Such a path must not be
/// resolved to the file behind the descriptor (replacing that file would wipe what the shell
/// appended to it, and a pipe has no file).
fn descriptor_target(path: &Path) -> Option<Target> {
    let text = path.to_str()?;
    let number = ["/dev/fd/", "/proc/self/fd/"]
        .iter()
        .find_map(|prefix| text.strip_prefix(prefix))
        .and_then(|n| n.parse::<u32>().ok());
    match (text, number) {
        ("/dev/stdout", _) | (_, Some(1)) => Some(Target::Stdout),
        ("/dev/stderr", _) | (_, Some(2)) => Some(Target::Stderr),
        (_, Some(_)) => Some(Target::Special(path.to_path_buf())),
        _ => None,
    }
}

/// Whether standard output was closed when the process started. Rust's runtime opens
/// `/dev/null` read-write on a closed descriptor 0–2 before `main`, so such a descriptor is
/// told from a `> /dev/null` redirection (write-only) by its access mode.
fn standard_output_closed() -> bool {
    #[cfg(target_os = "linux")]
    {
        let on_null =
            fs::read_link("/proc/self/fd/1").is_ok_and(|target| target == Path::new("/dev/null"));
        let read_write = || {
            let info = fs::read_to_string("/proc/self/fdinfo/1").unwrap_or_default();
            info.lines()
                .find_map(|line| line.strip_prefix("flags:"))
                .and_then(|flags| u32::from_str_radix(flags.trim(), 8).ok())
                .is_some_and(|flags| flags & 0o3 == 0o2)
        };
        on_null && read_write()
    }
    #[cfg(not(target_os = "linux"))]
    {
        false
    }
}

#[derive(Debug)]
struct Claim {
    /// As the user gave it (for messages and lookups).
    given: PathBuf,
    target: Target,
    temp: Option<PathBuf>,
    /// The temporary, open (and so locked) until it is renamed or removed.
    temp_file: Option<File>,
    bytes: Option<Vec<u8>>,
}

/// The inputs of a command, looked up once: an output is one of them when it resolves to the
/// same path, the same canonical file, or (on Unix) the same file by identity (a hard link). A
/// command over many meshes shares one set, so checking an output costs a few lookups, not a
/// pass over every input.
#[derive(Debug, Default)]
pub struct Inputs {
    /// Every input, resolved ([`resolve`]).
    resolved: BTreeSet<PathBuf>,
    /// The canonical path of every input that has one.
    canonical: BTreeSet<PathBuf>,
    /// The resolved path of every input that has no canonical path (it does not exist).
    missing: BTreeSet<PathBuf>,
    /// Device and inode of every existing input.
    identities: BTreeSet<(u64, u64)>,
}

impl Inputs {
    /// The set of `paths`.
    #[must_use]
    pub fn new(paths: &[&Path]) -> Self {
        let mut inputs = Self::default();
        for path in paths {
            let resolved = resolve(path);
            match fs::canonicalize(&resolved) {
                Ok(canonical) => {
                    if let Some(id) = identity(&canonical) {
                        inputs.identities.insert(id);
                    }
                    inputs.canonical.insert(canonical);
                }
                Err(_) => {
                    inputs.missing.insert(resolved.clone());
                }
            }
            inputs.resolved.insert(resolved);
        }
        inputs
    }

    /// Whether the resolved output path `resolved` is one of the inputs.
    fn contains(&self, resolved: &Path) -> bool {
        match fs::canonicalize(resolved) {
            Ok(canonical) => {
                self.canonical.contains(&canonical)
                    || self.missing.contains(resolved)
                    || identity(&canonical).is_some_and(|id| self.identities.contains(&id))
            }
            Err(_) => self.resolved.contains(resolved),
        }
    }
}

/// Device and inode of an existing file.
#[cfg(unix)]
fn identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn identity(_: &Path) -> Option<(u64, u64)> {
    None
}

/// The outputs of one command.
#[derive(Debug, Default)]
pub struct Outputs {
    inputs: std::sync::Arc<Inputs>,
    folders: Vec<PathBuf>,
    claims: Vec<Claim>,
}

/// A new temporary sibling of `path` (`.NAME.tmp-PID-N`), created and locked for as long as the
/// returned file is open: a process in another PID namespace, or on another host sharing the
/// folder, cannot take it for one that a killed run left (see [`remove_stale_temporaries`]).
pub(crate) fn create_temporary(path: &Path) -> std::io::Result<(PathBuf, File)> {
    let temp = temporary_sibling(path);
    let file = File::create(&temp)?;
    // A file system without locks still gets its temporary; only the PID rule protects it.
    let _unlocked = file.lock();
    Ok((temp, file))
}

/// The longest file name most file systems take (bytes).
const NAME_MAX: usize = 255;

fn temporary_sibling(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy());
    let suffix = format!(
        ".tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    // An output whose own name is near the limit still gets a temporary: its name is cut (at
    // a character boundary) so that the dot, the name and the suffix fit.
    let room = NAME_MAX - 1 - suffix.len();
    let mut end = name.len().min(room);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    path.with_file_name(format!(".{}{suffix}", &name[..end]))
}

/// The file a write to `path` lands in: a symbolic link's target (relative to the link's
/// folder), else `path` itself, made absolute.
fn resolve(path: &Path) -> PathBuf {
    let mut current = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    for _ in 0..32 {
        match fs::read_link(&current) {
            Ok(target) => {
                current = match current.parent() {
                    Some(folder) if target.is_relative() => folder.join(target),
                    _ => target,
                };
            }
            Err(_) => break,
        }
    }
    current
}

/// The same file, compared by resolved path (and by identity when both exist).
fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::canonicalize(a), fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

impl Outputs {
    /// Outputs of a command that reads `inputs`.
    #[must_use]
    pub fn new(inputs: &[&Path]) -> Self {
        Self::of_inputs(std::sync::Arc::new(Inputs::new(inputs)))
    }

    /// Outputs of a command that reads `inputs`, a set shared with other commands of one run.
    #[must_use]
    pub fn of_inputs(inputs: std::sync::Arc<Inputs>) -> Self {
        Self {
            inputs,
            folders: Vec::new(),
            claims: Vec::new(),
        }
    }

    /// Reserves `folder` (a work folder the command will create or fill): no output may be it.
    pub fn reserve_folder(&mut self, folder: &Path) {
        self.folders.push(resolve(folder));
    }

    /// Checks `path` as an output and reserves it (`-`: standard output, when
    /// `allow_stdout`).
    pub fn claim(&mut self, path: &Path, allow_stdout: bool) -> Result<(), OutputError> {
        let names_stdout =
            path == Path::new("-") || matches!(descriptor_target(path), Some(Target::Stdout));
        if names_stdout && standard_output_closed() {
            return Err(OutputError::StdoutClosed(path.to_path_buf()));
        }
        if path == Path::new("-") {
            if !allow_stdout {
                return Err(OutputError::NoStdout);
            }
            self.claims.push(Claim {
                given: path.to_path_buf(),
                target: Target::Stdout,
                temp: None,
                temp_file: None,
                bytes: None,
            });
            return Ok(());
        }
        if let Some(target) = descriptor_target(path) {
            self.claims.push(Claim {
                given: path.to_path_buf(),
                target,
                temp: None,
                temp_file: None,
                bytes: None,
            });
            return Ok(());
        }
        let resolved = resolve(path);
        if fs::symlink_metadata(&resolved).is_ok_and(|m| m.file_type().is_symlink()) {
            // Still a link after following 32: a loop (or a chain no one means).
            return Err(OutputError::Io(
                path.to_path_buf(),
                "a loop of symbolic links".into(),
            ));
        }
        if self.inputs.contains(&resolved) {
            return Err(OutputError::IsInput(path.to_path_buf()));
        }
        if self
            .folders
            .iter()
            .any(|f| *f == resolved || same_file(f, &resolved))
        {
            return Err(OutputError::IsWorkFolder(path.to_path_buf()));
        }
        let is_file = fs::metadata(&resolved).is_ok_and(|m| m.is_file());
        let taken = self.claims.iter().any(|c| match &c.target {
            Target::File(p) => same_file(p, &resolved),
            // A device or FIFO named twice is written twice, in place.
            Target::Special(p) => is_file && same_file(p, &resolved),
            Target::Stdout | Target::Stderr => false,
        });
        if taken {
            return Err(OutputError::Duplicate(path.to_path_buf()));
        }
        let io = |e: std::io::Error| OutputError::Io(path.to_path_buf(), e.to_string());
        let target = match fs::metadata(&resolved) {
            Ok(m) if m.is_dir() => return Err(OutputError::IsFolder(path.to_path_buf())),
            Ok(m) if !m.is_file() => {
                // A device or FIFO, written in place at the commit (not opened now: a FIFO
                // without a reader would block).
                if m.permissions().readonly() {
                    return Err(OutputError::Io(path.to_path_buf(), "read-only".into()));
                }
                Target::Special(resolved)
            }
            _ => {
                let folder = resolved
                    .parent()
                    .filter(|p| !p.as_os_str().is_empty())
                    .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
                if !folder.is_dir() {
                    let shown = path
                        .parent()
                        .filter(|p| !p.as_os_str().is_empty())
                        .map_or_else(|| folder.clone(), Path::to_path_buf);
                    return Err(OutputError::NoFolder(path.to_path_buf(), shown));
                }
                // The folder must take a new file: try one.
                let probe = temporary_sibling(&resolved);
                File::create(&probe).map_err(io)?;
                let _removed = fs::remove_file(&probe);
                Target::File(resolved)
            }
        };
        self.claims.push(Claim {
            given: path.to_path_buf(),
            target,
            temp: None,
            temp_file: None,
            bytes: None,
        });
        Ok(())
    }

    /// True when `path` was claimed.
    #[must_use]
    pub fn is_claimed(&self, path: &Path) -> bool {
        self.claims.iter().any(|c| c.given == path)
    }

    /// Writes the claimed output `path` (to its temporary, or to memory for standard output and
    /// special files).
    pub fn write(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), OutputError> {
        // A stream named for two outputs has two claims: the first one not yet written.
        let claim = self
            .claims
            .iter_mut()
            .filter(|c| c.given == path)
            .reduce(|first, next| {
                if first.target.is_stream() && first.bytes.is_some() {
                    next
                } else {
                    first
                }
            })
            .ok_or_else(|| OutputError::NotClaimed(path.to_path_buf()))?;
        let io = |e: std::io::Error| OutputError::Io(path.to_path_buf(), e.to_string());
        match &claim.target {
            Target::File(final_path) => {
                if let Some(old) = claim.temp.take() {
                    claim.temp_file = None;
                    let _removed = fs::remove_file(old);
                }
                let (temp, file) = create_temporary(final_path).map_err(io)?;
                let result = (|| {
                    let mut writer = BufWriter::with_capacity(1 << 20, &file);
                    write(&mut writer)?;
                    writer.flush()?;
                    drop(writer);
                    file.sync_data()
                })();
                if let Err(e) = result {
                    let _removed = fs::remove_file(&temp);
                    return Err(io(e));
                }
                claim.temp = Some(temp);
                claim.temp_file = Some(file);
            }
            Target::Special(_) | Target::Stdout | Target::Stderr => {
                let mut bytes = Vec::new();
                write(&mut bytes).map_err(io)?;
                claim.bytes = Some(bytes);
            }
        }
        Ok(())
    }

    /// Puts every written output in place; returns what goes to standard output (empty when
    /// nothing does). Claimed outputs that were never written are left alone.
    pub fn commit(mut self) -> Result<Vec<u8>, OutputError> {
        let mut stdout = Vec::new();
        // Devices and FIFOs first: a write to them can fail (a full device) and cannot be
        // undone, while the renames after them practically cannot fail.
        self.claims
            .sort_by_key(|c| !matches!(c.target, Target::Special(_)));
        // Every file's place is checked before the first rename, so that one that became a
        // folder meanwhile (or lost its folder) fails the command with every file unchanged.
        // Two commands writing the same output set (`o.seg` and `o.json`) commit one after the
        // other, not interleaved: the folders of the files are held locked (in path order, so
        // two sets never wait on each other) while the set is checked and renamed. A folder
        // that cannot be locked (a system without directory locks) is renamed into unlocked.
        let mut folders: Vec<PathBuf> = self
            .claims
            .iter()
            .filter_map(|c| match (&c.target, &c.temp) {
                (Target::File(path), Some(_)) => path
                    .parent()
                    .map(|folder| fs::canonicalize(folder).unwrap_or_else(|_| folder.into())),
                _ => None,
            })
            .collect();
        folders.sort();
        folders.dedup();
        let _held: Vec<File> = folders
            .iter()
            .filter_map(|folder| File::open(folder).ok())
            .filter(|folder| folder.lock().is_ok())
            .collect();
        for claim in &self.claims {
            if let (Target::File(final_path), Some(_)) = (&claim.target, &claim.temp) {
                let is_folder = fs::metadata(final_path).is_ok_and(|m| m.is_dir());
                if is_folder {
                    return Err(OutputError::IsFolder(claim.given.clone()));
                }
            }
        }
        for claim in &mut self.claims {
            let io = |e: std::io::Error| OutputError::Io(claim.given.clone(), e.to_string());
            match &claim.target {
                Target::File(final_path) => {
                    if let Some(temp) = claim.temp.take() {
                        fs::rename(&temp, final_path).map_err(|e| {
                            let _removed = fs::remove_file(&temp);
                            io(e)
                        })?;
                        claim.temp_file = None;
                    }
                }
                Target::Special(path) => {
                    if let Some(bytes) = claim.bytes.take() {
                        let mut file = OpenOptions::new().append(true).open(path).map_err(io)?;
                        file.write_all(&bytes)
                            .and_then(|()| file.flush())
                            .map_err(io)?;
                    }
                }
                Target::Stdout => stdout.extend(claim.bytes.take().unwrap_or_default()),
                Target::Stderr => {
                    if let Some(bytes) = claim.bytes.take() {
                        let mut stderr = std::io::stderr().lock();
                        stderr
                            .write_all(&bytes)
                            .and_then(|()| stderr.flush())
                            .map_err(io)?;
                    }
                }
            }
        }
        Ok(stdout)
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        for claim in &self.claims {
            if let Some(temp) = &claim.temp {
                let _removed = fs::remove_file(temp);
            }
        }
    }
}

/// Removes this program's temporaries (`.NAME.tmp-PID-N`) left in `folder` by a process that
/// no longer runs (on systems without `/proc`, those older than a day); returns how many.
#[allow(clippy::must_use_candidate)] // best effort: callers need not look
pub fn remove_stale_temporaries(folder: &Path) -> usize {
    let Ok(entries) = fs::read_dir(folder) else {
        return 0;
    };
    let proc_known = Path::new("/proc/self").exists();
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(pid) = stale_pid(name) else { continue };
        let running = if proc_known {
            Path::new("/proc").join(pid.to_string()).exists()
        } else {
            entry
                .metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_none_or(|age| age.as_secs() < 86_400)
        };
        if pid == std::process::id() || running {
            continue;
        }
        // The PID may be of another namespace or host: a temporary whose writer still holds
        // its lock is live. (Where the file system has no locks, the PID rule alone decides.)
        let path = entry.path();
        let held = File::open(&path).and_then(|file| match file.try_lock() {
            Ok(()) => Ok(Some(file)),
            Err(fs::TryLockError::WouldBlock) => Ok(None),
            Err(fs::TryLockError::Error(e)) => Err(e),
        });
        if let Ok(None) = held {
            continue;
        }
        if fs::remove_file(&path).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// The process id in a temporary's name `.NAME.tmp-PID-N`.
fn stale_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let at = rest.rfind(".tmp-")?;
    let mut parts = rest[at + 5..].split('-');
    let pid = parts.next()?.parse().ok()?;
    parts.next()?.parse::<u64>().ok()?;
    parts.next().is_none().then_some(pid)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_appear_together_and_failures_leave_files_alone() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.txt"), dir.path().join("b.txt"));
        fs::write(&a, "old a").unwrap();
        let mut out = Outputs::new(&[]);
        out.claim(&a, false).unwrap();
        out.claim(&b, false).unwrap();
        out.write(&a, |w| w.write_all(b"new a")).unwrap();
        assert_eq!(fs::read_to_string(&a).unwrap(), "old a");
        drop(out); // a failure before the commit
        assert_eq!(fs::read_to_string(&a).unwrap(), "old a");
        assert!(!b.exists());
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporaries left"
        );

        let mut out = Outputs::new(&[]);
        out.claim(&a, false).unwrap();
        out.claim(&b, false).unwrap();
        out.write(&a, |w| w.write_all(b"new a")).unwrap();
        out.write(&b, |w| w.write_all(b"new b")).unwrap();
        assert!(out.commit().unwrap().is_empty());
        assert_eq!(fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(fs::read_to_string(&b).unwrap(), "new b");
    }

    #[test]
    fn claims_refuse_inputs_duplicates_and_missing_folders() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.off");
        fs::write(&input, "OFF").unwrap();
        let mut out = Outputs::new(&[&input]);
        assert!(matches!(
            out.claim(&input, false),
            Err(OutputError::IsInput(_))
        ));
        let dotted = dir.path().join(".").join("in.off");
        assert!(matches!(
            out.claim(&dotted, false),
            Err(OutputError::IsInput(_))
        ));
        let x = dir.path().join("x.seg");
        out.claim(&x, false).unwrap();
        assert!(matches!(
            out.claim(&x, false),
            Err(OutputError::Duplicate(_))
        ));
        assert!(matches!(
            out.claim(&dir.path().join("no/such/x.seg"), false),
            Err(OutputError::NoFolder(..))
        ));
        assert!(matches!(
            out.claim(dir.path(), false),
            Err(OutputError::IsFolder(_))
        ));
        assert_eq!(out.claim(Path::new("-"), false), Err(OutputError::NoStdout));
        out.claim(Path::new("-"), true).unwrap();
        out.write(Path::new("-"), |w| w.write_all(b"labels"))
            .unwrap();
        assert_eq!(out.commit().unwrap(), b"labels");
    }

    #[cfg(unix)]
    #[test]
    fn a_link_keeps_pointing_at_its_replaced_target_and_devices_are_written_in_place() {
        use std::os::unix::fs::FileTypeExt;

        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.seg");
        let link = dir.path().join("link.seg");
        fs::write(&target, "old").unwrap();
        std::os::unix::fs::symlink("target.seg", &link).unwrap();
        let mut out = Outputs::new(&[]);
        out.claim(&link, false).unwrap();
        out.claim(Path::new("/dev/null"), false).unwrap();
        out.write(&link, |w| w.write_all(b"new")).unwrap();
        out.write(Path::new("/dev/null"), |w| w.write_all(b"gone"))
            .unwrap();
        out.commit().unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read_to_string(&target).unwrap(), "new");
        assert!(
            fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );
        // A device that refuses the bytes fails the commit.
        if Path::new("/dev/full").exists() {
            let mut out = Outputs::new(&[]);
            out.claim(Path::new("/dev/full"), false).unwrap();
            out.write(Path::new("/dev/full"), |w| w.write_all(b"x"))
                .unwrap();
            assert!(matches!(out.commit(), Err(OutputError::Io(..))));
        }
    }

    /// Issue 20 (case 19): a hard link of an input is that input.
    #[cfg(unix)]
    #[test]
    fn a_hard_link_of_an_input_is_no_output() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.obj");
        fs::write(&input, "v 0 0 0").unwrap();
        let link = dir.path().join("out.seg");
        fs::hard_link(&input, &link).unwrap();
        let inputs = std::sync::Arc::new(Inputs::new(&[&input]));
        let mut out = Outputs::of_inputs(std::sync::Arc::clone(&inputs));
        assert!(matches!(
            out.claim(&link, true),
            Err(OutputError::IsInput(_))
        ));
        // A missing input is matched by its path.
        let gone = dir.path().join("gone.obj");
        let mut out = Outputs::new(&[&gone]);
        assert!(matches!(
            out.claim(&gone, true),
            Err(OutputError::IsInput(_))
        ));
        out.claim(&dir.path().join("other.seg"), true).unwrap();
    }

    /// Issue 20 (case 19): a loop of symbolic links is an error, not replaced.
    #[cfg(unix)]
    #[test]
    fn a_loop_of_links_is_no_output() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.seg"), dir.path().join("b.seg"));
        std::os::unix::fs::symlink(&b, &a).unwrap();
        std::os::unix::fs::symlink(&a, &b).unwrap();
        let mut out = Outputs::new(&[]);
        let error = out.claim(&a, true).unwrap_err();
        assert!(
            error.to_string().contains("loop of symbolic links"),
            "{error}"
        );
        assert!(fs::symlink_metadata(&a).unwrap().file_type().is_symlink());
    }

    /// Issue 20 (case 19): an output named with up to 255 bytes gets a temporary too.
    #[test]
    fn long_names_get_temporaries_that_fit() {
        let dir = tempfile::tempdir().unwrap();
        for length in [240, 250, 255] {
            let name =
                format!("{}.seg", "é".repeat((length - 4) / 2)) + &"x".repeat((length - 4) % 2);
            assert_eq!(name.len(), length);
            let path = dir.path().join(&name);
            let mut out = Outputs::new(&[]);
            out.claim(&path, true).unwrap();
            out.write(&path, |w| w.write_all(b"1\n")).unwrap();
            out.commit().unwrap();
            assert_eq!(fs::read_to_string(&path).unwrap(), "1\n");
            assert_eq!(
                stale_pid(
                    &temporary_sibling(&path)
                        .file_name()
                        .unwrap()
                        .to_string_lossy()
                ),
                Some(std::process::id())
            );
        }
    }

    /// Issue 20 (case 7): the work folder is no output, and a place that became a folder after
    /// its claim fails the commit before any file is replaced.
    #[test]
    fn every_place_is_checked_before_the_first_rename() {
        let dir = tempfile::tempdir().unwrap();
        let (old, work) = (dir.path().join("a.seg"), dir.path().join("W"));
        fs::write(&old, "OLD").unwrap();
        let mut out = Outputs::new(&[]);
        out.reserve_folder(&work);
        assert!(matches!(
            out.claim(&work, true),
            Err(OutputError::IsWorkFolder(_))
        ));
        let later = dir.path().join("report.json");
        out.claim(&old, true).unwrap();
        out.claim(&later, true).unwrap();
        out.write(&old, |w| w.write_all(b"NEW")).unwrap();
        out.write(&later, |w| w.write_all(b"{}")).unwrap();
        fs::create_dir(&later).unwrap();
        assert!(matches!(out.commit(), Err(OutputError::IsFolder(_))));
        assert_eq!(fs::read_to_string(&old).unwrap(), "OLD");
        let left: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 2, "no temporary left: {left:?}");
    }

    /// Issue 20 (cases 3 and 19): standard output and error by any of their names are written
    /// through the process's own streams, never resolved to the file behind them and replaced;
    /// a stream or device named for two outputs takes both.
    #[cfg(unix)]
    #[test]
    fn standard_streams_and_devices_are_written_in_place_and_may_be_named_twice() {
        let mut out = Outputs::new(&[]);
        for path in ["-", "/dev/stdout", "/dev/fd/1", "/dev/null", "/dev/null"] {
            out.claim(Path::new(path), false).unwrap_or_else(|e| {
                assert_eq!(path, "-", "{e}");
                out.claim(Path::new(path), true).unwrap();
            });
        }
        for (path, text) in [
            ("-", "a"),
            ("/dev/stdout", "b"),
            ("/dev/fd/1", "c"),
            ("/dev/null", "d"),
            ("/dev/null", "e"),
        ] {
            out.write(Path::new(path), |w| w.write_all(text.as_bytes()))
                .unwrap();
        }
        assert_eq!(out.commit().unwrap(), b"abc");
        assert!(matches!(
            descriptor_target(Path::new("/dev/stderr")),
            Some(Target::Stderr)
        ));
        assert!(matches!(
            descriptor_target(Path::new("/proc/self/fd/7")),
            Some(Target::Special(_))
        ));
        assert!(descriptor_target(Path::new("/dev/fdx/1")).is_none());
    }

    #[test]
    fn stale_temporaries_of_finished_processes_are_removed() {
        assert_eq!(stale_pid(".a.art.tmp-123-4"), Some(123));
        assert_eq!(stale_pid(".a.tmp-x-4"), None);
        assert_eq!(stale_pid("a.art"), None);
        let dir = tempfile::tempdir().unwrap();
        // Process ids wrap far below this: no such process runs.
        let stale = dir.path().join(".m.seg.art.tmp-4000000000-7");
        fs::write(&stale, "partial").unwrap();
        let mine = dir
            .path()
            .join(format!(".n.art.tmp-{}-1", std::process::id()));
        fs::write(&mine, "in progress").unwrap();
        fs::write(dir.path().join("keep.art"), "kept").unwrap();
        // Issue 20 (case 6): a live writer in another PID namespace (its PID looks dead here)
        // holds its temporary's lock, so the temporary stays.
        let elsewhere = dir.path().join(".o.seg.tmp-4000000001-2");
        let writer = File::create(&elsewhere).unwrap();
        writer.lock().unwrap();
        assert_eq!(remove_stale_temporaries(dir.path()), 1);
        assert!(!stale.exists() && mine.exists() && elsewhere.exists());
        drop(writer);
        assert_eq!(
            remove_stale_temporaries(dir.path()),
            1,
            "once let go, it is stale"
        );
        assert!(!elsewhere.exists());
    }

    /// Issue 20 (case 20): two writers of one output set never leave files of both.
    #[test]
    fn concurrent_commits_of_one_output_set_do_not_interleave() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("o.seg"), dir.path().join("o.json"));
        for round in 0..200 {
            std::thread::scope(|scope| {
                for writer in ["first", "second"] {
                    let (a, b) = (&a, &b);
                    scope.spawn(move || {
                        let mut out = Outputs::new(&[]);
                        out.claim(a, true).unwrap();
                        out.claim(b, true).unwrap();
                        out.write(a, |w| w.write_all(writer.as_bytes())).unwrap();
                        out.write(b, |w| w.write_all(writer.as_bytes())).unwrap();
                        out.commit().unwrap();
                    });
                }
            });
            assert_eq!(
                fs::read_to_string(&a).unwrap(),
                fs::read_to_string(&b).unwrap(),
                "round {round}"
            );
        }
    }

    /// The temporaries of this process are locked while they exist.
    #[test]
    fn a_written_output_holds_its_temporary_locked_until_the_commit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.seg");
        let mut out = Outputs::new(&[]);
        out.claim(&path, true).unwrap();
        out.write(&path, |w| w.write_all(b"1\n")).unwrap();
        let temp = out.claims[0].temp.clone().unwrap();
        let other = File::open(&temp).unwrap();
        assert!(matches!(
            other.try_lock(),
            Err(fs::TryLockError::WouldBlock)
        ));
        out.commit().unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "1\n");
    }
}
