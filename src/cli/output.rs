//! Where the commands write, for every command alike:
//!
//! - every output is checked before the work starts: an existing file or
//!   folder is only replaced with `--force`, a missing folder on the way is
//!   created (and removed again if the command fails), and the file is
//!   opened where it will live, so that a folder one cannot write to is
//!   said at once, not after the work;
//! - each output is written under a temporary name beside its place (a
//!   report or plots folder is built whole in a temporary sibling folder)
//!   and renamed into place only when the command succeeds, so a failing
//!   command leaves nothing new behind and `--force` leaves no stale file
//!   of an earlier run in a folder it replaces;
//! - `-` is standard output where the output is one stream (a record, a
//!   parameter file); the command's own text then goes to standard error.
//!
//! And what the tool does with its streams: a reader that goes away ends it
//! quietly, and an error's causes are printed once each.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

/// The files a report or a plots folder holds: [`Outputs::folder`] replaces
/// with `--force` only a folder that holds nothing else.
const FOLDER_FILES: [&str; 4] = ["md", "html", "svg", "png"];

/// The outputs of a measurement command (compare, diagnose, fit,
/// calibrate), staged: the workflow writes to the temporary places.
pub struct Measurement {
    outputs: Outputs,
    params: Option<PathBuf>,
    report: Option<PathBuf>,
}

/// Stages a measurement command's parameter file (`--out`, `-` for
/// standard output) and report folder (`--report`).
pub fn measurement(
    force: bool,
    json: bool,
    params: Option<&Path>,
    report: Option<&Path>,
) -> Result<Measurement> {
    let mut outputs = Outputs::new(force).with_json(json);
    let params = params.map(|p| outputs.file("--out", p)).transpose()?;
    let report = report.map(|p| outputs.folder("--report", p)).transpose()?;
    Ok(Measurement {
        outputs,
        params,
        report,
    })
}

impl Measurement {
    /// Where the workflow writes: the staged places, fresh, so it replaces what it finds.
    pub fn options(&self) -> crate::measurement::options::Outputs<'_> {
        crate::measurement::options::Outputs {
            report: self.report.as_deref(),
            params: self.params.as_deref(),
            force: true,
        }
    }

    pub fn commit(self) -> Result<()> {
        self.outputs.commit()
    }
}

/// The outputs of one command, staged until [`Outputs::commit`].
pub struct Outputs {
    force: bool,
    /// Standard output already carries the command's `--json`.
    json: bool,
    staged: Vec<Staged>,
    /// Folders made for the outputs, outermost first; removed again unless committed.
    created: Vec<PathBuf>,
}

enum Staged {
    File {
        target: PathBuf,
        temp: tempfile::NamedTempFile,
    },
    Folder {
        target: PathBuf,
        temp: tempfile::TempDir,
    },
    Stdout {
        temp: tempfile::NamedTempFile,
    },
}

impl Staged {
    fn target(&self) -> Option<&Path> {
        match self {
            Staged::File { target, .. } | Staged::Folder { target, .. } => Some(target),
            Staged::Stdout { .. } => None,
        }
    }
}

/// What an output replaced, kept aside until every output is in place.
enum Aside {
    File(tempfile::TempPath),
    Folder(tempfile::TempDir),
}

impl Aside {
    fn path(&self) -> &Path {
        match self {
            Aside::File(p) => p,
            Aside::Folder(d) => d.path(),
        }
    }
}

impl Outputs {
    /// Outputs that replace existing ones only with `force`.
    pub fn new(force: bool) -> Self {
        Self {
            force,
            json: false,
            staged: Vec::new(),
            created: Vec::new(),
        }
    }

    /// Standard output carries the command's JSON, so `-` cannot stand for a file.
    pub fn with_json(mut self, json: bool) -> Self {
        self.json = json;
        self
    }

    /// An output file (`option`, e.g. `--out`), or standard output for `-`:
    /// the path the command writes it to, a temporary file beside it.
    pub fn file(&mut self, option: &str, path: &Path) -> Result<PathBuf> {
        if path.as_os_str() == "-" {
            if self.json {
                bail!(
                    "{option} -: standard output carries the --json; name a file, or drop --json"
                );
            }
            let temp = builder(".stdout.", 0o600).tempfile()?;
            let at = temp.path().to_path_buf();
            // The command's text goes to standard error from now on.
            text_to_stderr()?;
            self.staged.push(Staged::Stdout { temp });
            return Ok(at);
        }
        self.no_overlap(option, path)?;
        let name = file_name(option, path)?;
        if path.is_dir() {
            bail!("{}: is a folder; {option} names a file", path.display());
        }
        if path.exists() && !self.force {
            bail!(
                "{}: already exists; pass --force to overwrite it",
                path.display()
            );
        }
        let folder = self.folder_for(path)?;
        let temp = builder(&format!(".{name}."), 0o666)
            .suffix(".tmp")
            .tempfile_in(&folder)
            .map_err(|e| anyhow::anyhow!("{}: cannot write there: {e}", folder.display()))?;
        let at = temp.path().to_path_buf();
        self.staged.push(Staged::File {
            target: path.to_path_buf(),
            temp,
        });
        Ok(at)
    }

    /// An output folder (`--report`, `--plots`): the path of the empty
    /// temporary folder beside it that the command fills.
    pub fn folder(&mut self, option: &str, path: &Path) -> Result<PathBuf> {
        if path.as_os_str() == "-" {
            bail!("{option} -: a folder, which standard output cannot stand for; name a folder");
        }
        self.no_overlap(option, path)?;
        let name = file_name(option, path)?;
        if path.exists() {
            if !path.is_dir() {
                bail!(
                    "{}: is a file, not a folder; {option} names a folder",
                    path.display()
                );
            }
            let entries = entries(path)?;
            if !entries.is_empty() {
                if !self.force {
                    bail!(
                        "{}: already exists; pass --force to replace it (the whole folder)",
                        path.display()
                    );
                }
                if let Some(other) = entries.iter().find(|e| !ours(path, e)) {
                    bail!(
                        "{}: not replaced: it holds `{}`, which {option} does not write; remove the folder or name another",
                        path.display(),
                        other
                    );
                }
            }
        }
        let parent = self.folder_for(path)?;
        let temp = builder(&format!(".{name}."), 0o777)
            .tempdir_in(&parent)
            .map_err(|e| anyhow::anyhow!("{}: cannot write there: {e}", parent.display()))?;
        let at = temp.path().to_path_buf();
        self.staged.push(Staged::Folder {
            target: path.to_path_buf(),
            temp,
        });
        Ok(at)
    }

    /// Puts every output in place: what existing outputs they replace is
    /// moved aside first and deleted once all are in place, or moved back
    /// if one cannot be placed. Standard output comes last.
    pub fn commit(mut self) -> Result<()> {
        let staged = std::mem::take(&mut self.staged);
        let mut placed: Vec<(PathBuf, Option<Aside>)> = Vec::new();
        let mut stdout = Vec::new();
        let mut failure = None;
        for item in staged {
            match item {
                Staged::Stdout { temp } => stdout.push(temp),
                Staged::File { target, temp } => match self.place_file(&target, temp) {
                    Ok(aside) => placed.push((target, aside)),
                    Err(e) => {
                        failure = Some(e);
                        break;
                    }
                },
                Staged::Folder { target, temp } => match self.place_folder(&target, temp) {
                    Ok(aside) => placed.push((target, aside)),
                    Err(e) => {
                        failure = Some(e);
                        break;
                    }
                },
            }
        }
        if let Some(e) = failure {
            for (target, aside) in placed.into_iter().rev() {
                if target.is_dir() {
                    let _ = std::fs::remove_dir_all(&target);
                } else {
                    let _ = std::fs::remove_file(&target);
                }
                if let Some(aside) = aside {
                    let _ = std::fs::rename(aside.path(), &target);
                }
            }
            return Err(e);
        }
        // Everything is in place: the folders made for it stay, what was replaced goes.
        self.created.clear();
        drop(placed);
        for temp in stdout {
            use std::io::Write;
            let mut file = temp.reopen()?;
            let mut out = original_stdout();
            std::io::copy(&mut file, &mut out)?;
            out.flush()?;
        }
        Ok(())
    }

    fn place_file(&self, target: &Path, temp: tempfile::NamedTempFile) -> Result<Option<Aside>> {
        let aside = self.move_aside(target, false)?;
        if let Err(e) = temp.persist(target) {
            if let Some(aside) = &aside {
                let _ = std::fs::rename(aside.path(), target);
            }
            bail!("{}: cannot write it: {}", target.display(), e.error);
        }
        Ok(aside)
    }

    fn place_folder(&self, target: &Path, temp: tempfile::TempDir) -> Result<Option<Aside>> {
        let aside = self.move_aside(target, true)?;
        let staged = temp.keep();
        if let Err(e) = std::fs::rename(&staged, target) {
            let _ = std::fs::remove_dir_all(&staged);
            if let Some(aside) = &aside {
                let _ = std::fs::rename(aside.path(), target);
            }
            bail!("{}: cannot write it: {e}", target.display());
        }
        Ok(aside)
    }

    /// An existing output moved to a temporary name beside it (it appeared
    /// since the check: refused without `--force`, unless an empty folder).
    fn move_aside(&self, target: &Path, folder: bool) -> Result<Option<Aside>> {
        if !target.exists() {
            return Ok(None);
        }
        let empty = folder && entries(target)?.is_empty();
        if !self.force && !empty {
            bail!(
                "{}: already exists; pass --force to overwrite it",
                target.display()
            );
        }
        let parent = parent_of(target);
        let name = file_name("", target)?;
        let prefix = format!(".{name}.old.");
        let aside = if folder {
            Aside::Folder(builder(&prefix, 0o700).tempdir_in(&parent)?)
        } else {
            Aside::File(
                builder(&prefix, 0o600)
                    .tempfile_in(&parent)?
                    .into_temp_path(),
            )
        };
        std::fs::rename(target, aside.path())
            .map_err(|e| anyhow::anyhow!("{}: cannot replace it: {e}", target.display()))?;
        Ok(Some(aside))
    }

    /// Refuses two outputs at one place, or one inside another.
    fn no_overlap(&self, option: &str, path: &Path) -> Result<()> {
        let this = absolute(path);
        for other in self.staged.iter().filter_map(Staged::target) {
            let other_abs = absolute(other);
            if this.starts_with(&other_abs) || other_abs.starts_with(&this) {
                bail!(
                    "{option} {}: overlaps another output of the command ({}); name separate places",
                    path.display(),
                    other.display()
                );
            }
        }
        Ok(())
    }

    /// The folder `path` goes into, made (with the folders on the way) if missing.
    fn folder_for(&mut self, path: &Path) -> Result<PathBuf> {
        let parent = parent_of(path);
        let mut missing = Vec::new();
        let mut at = parent.as_path();
        loop {
            if at.exists() {
                if !at.is_dir() {
                    bail!(
                        "{}: cannot go into {}, a file, not a folder",
                        path.display(),
                        at.display()
                    );
                }
                break;
            }
            missing.push(at.to_path_buf());
            match at.parent() {
                Some(p) if !p.as_os_str().is_empty() => at = p,
                _ => break,
            }
        }
        for dir in missing.into_iter().rev() {
            std::fs::create_dir(&dir)
                .map_err(|e| anyhow::anyhow!("{}: cannot create the folder: {e}", dir.display()))?;
            self.created.push(dir);
        }
        Ok(parent)
    }
}

impl Drop for Outputs {
    /// A command that failed: its temporary files and folders go, then the
    /// folders made for them.
    fn drop(&mut self) {
        self.staged.clear();
        for dir in self.created.drain(..).rev() {
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// A temporary file or folder named `prefix…`, created with `mode` less the
/// umask (as any file the user makes; tempfile's own default is private).
fn builder(prefix: &str, mode: u32) -> tempfile::Builder<'_, 'static> {
    let mut b = tempfile::Builder::new();
    b.prefix(prefix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(mode));
    }
    #[cfg(not(unix))]
    let _ = mode;
    b
}

fn file_name(option: &str, path: &Path) -> Result<String> {
    match path.file_name() {
        Some(n) => Ok(n.to_string_lossy().into_owned()),
        None => bail!("{option} {}: name a file or folder", path.display()),
    }
}

fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

fn entries(dir: &Path) -> Result<Vec<String>> {
    let read = std::fs::read_dir(dir)
        .map_err(|e| anyhow::anyhow!("{}: cannot read the folder: {e}", dir.display()))?;
    let mut names = Vec::new();
    for entry in read {
        names.push(entry?.file_name().to_string_lossy().into_owned());
    }
    Ok(names)
}

/// Whether `name` in `dir` is a file a report or plots folder holds.
fn ours(dir: &Path, name: &str) -> bool {
    let path = dir.join(name);
    let is_file = std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file());
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    is_file && FOLDER_FILES.contains(&extension)
}

/// The process's standard output as it was before [`text_to_stderr`].
fn original_stdout() -> Box<dyn std::io::Write> {
    #[cfg(unix)]
    {
        use std::os::fd::FromRawFd;
        let fd = SAVED_STDOUT.load(std::sync::atomic::Ordering::Relaxed);
        if fd >= 0 {
            // SAFETY: the descriptor was duplicated by `text_to_stderr` and is
            // owned here alone from now on.
            let file = unsafe { std::fs::File::from_raw_fd(fd) };
            SAVED_STDOUT.store(-1, std::sync::atomic::Ordering::Relaxed);
            return Box::new(file);
        }
    }
    Box::new(std::io::stdout())
}

#[cfg(unix)]
static SAVED_STDOUT: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(-1);

/// Standard output is for a file (`-`): everything the command prints there
/// (its text, its tables) goes to standard error instead.
fn text_to_stderr() -> Result<()> {
    #[cfg(unix)]
    {
        use std::io::Write;
        use std::sync::atomic::Ordering;
        if SAVED_STDOUT.load(Ordering::Relaxed) >= 0 {
            bail!("only one output can go to standard output (`-`)");
        }
        std::io::stdout().flush()?;
        // SAFETY: plain descriptor calls on the process's own standard streams.
        let saved = unsafe { libc::dup(1) };
        if saved < 0 || unsafe { libc::dup2(2, 1) } < 0 {
            bail!(
                "cannot send the text to standard error: {}",
                std::io::Error::last_os_error()
            );
        }
        SAVED_STDOUT.store(saved, Ordering::Relaxed);
        Ok(())
    }
    #[cfg(not(unix))]
    bail!("`-` for standard output needs a Unix system here; name a file")
}

/// A reader that goes away (`mrpedal paper | head`) ends the tool quietly,
/// as it ends any command-line tool: the write that finds the pipe closed
/// ends the process by SIGPIPE (status 141 in a shell), whatever writes.
pub fn quiet_on_broken_pipe() {
    #[cfg(unix)]
    // SAFETY: restores the default disposition the Rust runtime changed at
    // start; no handler is installed.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// An error and its causes, each said once: a cause whose text the message
/// already carries (`path: No such file or directory` over the I/O error
/// itself) is not repeated.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let said = cause.to_string();
        if said.is_empty() || text.contains(&said) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&said);
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cause_the_message_carries_is_said_once() {
        let io = std::io::Error::from(std::io::ErrorKind::NotFound);
        let said = io.to_string();
        let e = anyhow::Error::new(io).context(format!("x.csv: {said}"));
        assert_eq!(error_text(&e), format!("x.csv: {said}"));
        let e = anyhow::anyhow!("inner").context("outer");
        assert_eq!(error_text(&e), "outer: inner");
    }

    #[test]
    fn a_failed_command_leaves_nothing_and_a_folder_is_replaced_whole() {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path();
        // Nothing committed: no file, no folder made for it.
        {
            let mut o = Outputs::new(false);
            let at = o.file("--out", &d.join("new/sub/p.json")).unwrap();
            std::fs::write(at, "x").unwrap();
            let rep = o.folder("--report", &d.join("rep")).unwrap();
            std::fs::write(rep.join("a.svg"), "x").unwrap();
        }
        assert_eq!(entries(d).unwrap(), Vec::<String>::new());
        // An earlier report with a stale chart, replaced whole.
        std::fs::create_dir(d.join("rep")).unwrap();
        std::fs::write(d.join("rep/stale.svg"), "old").unwrap();
        assert!(
            Outputs::new(false)
                .folder("--report", &d.join("rep"))
                .is_err()
        );
        let mut o = Outputs::new(true);
        let rep = o.folder("--report", &d.join("rep")).unwrap();
        std::fs::write(rep.join("index.md"), "new").unwrap();
        o.commit().unwrap();
        assert_eq!(entries(&d.join("rep")).unwrap(), vec!["index.md"]);
        assert_eq!(entries(d).unwrap(), vec!["rep"]);
        // A folder holding what a report does not write is not replaced.
        std::fs::write(d.join("rep/data.csv"), "keep").unwrap();
        let e = Outputs::new(true).folder("--report", &d.join("rep"));
        assert!(e.unwrap_err().to_string().contains("data.csv"));
    }
}
