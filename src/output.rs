//! Output files written atomically: to a temporary name beside the target,
//! then renamed, so an interrupted or failed write never leaves a file that
//! looks complete.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {cause}")]
pub struct OutputError {
    pub path: String,
    pub cause: String,
}

impl OutputError {
    pub fn new(path: &Path, cause: impl std::fmt::Display) -> Self {
        OutputError { path: path.display().to_string(), cause: cause.to_string() }
    }
}

/// Writes `path` through `fill`; on any error the temporary file is removed
/// and `path` is left as it was.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let name = path.file_name().ok_or_else(|| OutputError::new(path, "not a file name"))?;
    let tmp: PathBuf = path.with_file_name(format!(".{}.tmp{}", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        fill(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        OutputError::new(path, e)
    })
}

/// Fails early, before any long computation, when `path` could not be
/// written: it is a directory, or its directory is missing or not writable.
pub fn check_writable(path: &Path) -> Result<(), OutputError> {
    if path.is_dir() {
        return Err(OutputError::new(path, "is a directory, not a file"));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    probe(dir, path)
}

/// Whether a file can be made in the existing directory `dir` (a probe
/// created and removed); an error is reported against `target`.
fn probe(dir: &Path, target: &Path) -> Result<(), OutputError> {
    let probe = dir.join(format!(".railmodes-probe{}", std::process::id()));
    File::create(&probe).map_err(|e| OutputError::new(target, e))?;
    std::fs::remove_file(&probe).map_err(|e| OutputError::new(target, e))
}

/// Fails early when the output directory `dir` could not be made or written:
/// it is a file, or the nearest ancestor that exists is not a writable
/// directory. Nothing is created.
pub fn check_dir_creatable(dir: &Path) -> Result<(), OutputError> {
    if dir.exists() && !dir.is_dir() {
        return Err(OutputError::new(dir, "is a file, not a directory"));
    }
    let mut existing = dir;
    while !existing.exists() {
        existing = match existing.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
    }
    if !existing.is_dir() {
        return Err(OutputError::new(dir, format!("{} is not a directory", existing.display())));
    }
    probe(existing, dir)
}

/// Creates a directory (and its parents) for output, with a clear error.
pub fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| OutputError::new(dir, e))
}

/// `dir/.name.tmpPID` for `dir/name`: where a file or directory is written
/// before it is renamed into place.
pub fn temporary_beside(path: &Path) -> Result<PathBuf, OutputError> {
    let name = path.file_name().ok_or_else(|| OutputError::new(path, "not a file or directory name"))?;
    Ok(path.with_file_name(format!(".{}.tmp{}", name.to_string_lossy(), std::process::id())))
}

/// An output directory written beside its target and moved into place by
/// [`commit`](Self::commit); dropped uncommitted, it is removed, so a failed
/// or interrupted run leaves the target as it was.
pub struct StagedDir {
    target: PathBuf,
    dir: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// A new empty staging directory for `target`, whose parent must exist.
    pub fn new(target: &Path) -> Result<StagedDir, OutputError> {
        if target.is_file() {
            return Err(OutputError::new(target, "is a file, not a directory"));
        }
        let dir = temporary_beside(target)?;
        // A leftover of a killed run with the same process id goes first.
        let _ = std::fs::remove_dir_all(&dir);
        // Not create_dir_all: a missing parent is the caller's error.
        std::fs::create_dir(&dir).map_err(|e| OutputError::new(target, e))?;
        Ok(StagedDir { target: target.to_path_buf(), dir, committed: false })
    }

    /// Where the files go until the commit.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Replaces the target by the staged directory: an old target is renamed
    /// away, the new one renamed in, then the old one removed.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let fail = |e: std::io::Error| OutputError::new(&self.target, e);
        let old = self.dir.with_extension("old");
        let had_old = self.target.exists();
        if had_old {
            let _ = std::fs::remove_dir_all(&old);
            std::fs::rename(&self.target, &old).map_err(fail)?;
        }
        if let Err(e) = std::fs::rename(&self.dir, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(fail(e));
        }
        self.committed = true;
        if had_old {
            std::fs::remove_dir_all(&old).map_err(fail)?;
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// An output file written beside its target (by a streaming encoder, where
/// [`write_atomic`]'s closure does not fit) and renamed into place by
/// [`commit`](Self::commit); dropped uncommitted, it is removed.
pub struct StagedFile {
    target: PathBuf,
    file: PathBuf,
    committed: bool,
}

impl StagedFile {
    pub fn new(target: &Path) -> Result<StagedFile, OutputError> {
        Ok(StagedFile { target: target.to_path_buf(), file: temporary_beside(target)?, committed: false })
    }

    /// The staged file, created empty.
    pub fn create(&self) -> Result<File, OutputError> {
        File::create(&self.file).map_err(|e| OutputError::new(&self.target, e))
    }

    /// Syncs the staged file and renames it onto the target.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let fail = |e: std::io::Error| OutputError::new(&self.target, e);
        File::open(&self.file).and_then(|f| f.sync_all()).map_err(fail)?;
        std::fs::rename(&self.file, &self.target).map_err(fail)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for StagedFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.file);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_fill_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("railmodes-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("x.txt");
        let err = write_atomic(&target, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        write_atomic(&target, |w| w.write_all(b"ok")).unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "ok");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A staged directory replaces its target only on commit; dropped, it
    /// leaves the old target untouched and no staging directory behind.
    #[test]
    fn staged_directory_replaces_its_target_only_on_commit() {
        let root = std::env::temp_dir().join(format!("railmodes-staged-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("report")).unwrap();
        std::fs::write(root.join("report/old.txt"), "old").unwrap();
        let staged = StagedDir::new(&root.join("report")).unwrap();
        std::fs::write(staged.path().join("new.txt"), "new").unwrap();
        drop(staged);
        let names = |dir: &Path| -> Vec<String> {
            let mut n: Vec<String> =
                std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
            n.sort();
            n
        };
        assert_eq!(names(&root), ["report"]);
        assert_eq!(names(&root.join("report")), ["old.txt"]);
        let staged = StagedDir::new(&root.join("report")).unwrap();
        std::fs::write(staged.path().join("new.txt"), "new").unwrap();
        staged.commit().unwrap();
        assert_eq!(names(&root), ["report"]);
        assert_eq!(names(&root.join("report")), ["new.txt"]);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
