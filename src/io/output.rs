//! Outputs: a file written under a temporary name beside its final name and
//! renamed only on success, or standard output (`-`); gzip when the name ends
//! in `.gz`.
//!
//! An [`Output`] dropped without [`Output::commit`] removes its temporary file,
//! so a failed run never leaves a file that looks complete. The temporary files
//! open at a time are kept in a process-wide list too, so that a binary ended by
//! a signal can remove them ([`remove_temporaries_then`], [`crate::cli::install_signal_cleanup`]):
//! destructors do not run then.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use super::gzblocks::BlockGzWriter;

const OUTPUT_BUFFER: usize = 256 << 10;

/// The temporary files of the outputs that exist now (created, not yet renamed or removed).
/// Each is created, renamed and removed under this lock, so the cleanup of
/// [`remove_temporaries_then`] sees every one that exists and none that is already renamed.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The list of temporary files; a thread that panicked while holding it left it consistent
/// (every change is one push or one removal), so poisoning is ignored.
fn temporaries() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Create the temporary file `temp` and list it.
fn create_temporary(temp: &Path) -> io::Result<File> {
    let mut list = temporaries();
    let file = File::create(temp)?;
    list.push(temp.to_path_buf());
    Ok(file)
}

/// Take `temp` off the list (it was renamed or removed).
fn unlist(list: &mut Vec<PathBuf>, temp: &Path) {
    if let Some(k) = list.iter().position(|p| p == temp) {
        list.swap_remove(k);
    }
}

/// Remove every temporary output file that exists now, then run `last` with no new one
/// created, renamed or removed meanwhile (the list stays locked: `last` is meant to end the
/// process, e.g. `std::process::exit`, and outputs of other threads wait until it has).
/// For a signal that ends the process: destructors do not run then.
pub fn remove_temporaries_then<T>(last: impl FnOnce() -> T) -> T {
    let mut list = temporaries();
    for temp in list.drain(..) {
        let _ = std::fs::remove_file(temp);
    }
    last()
}

enum Sink {
    Stdout(BufWriter<io::Stdout>),
    File(BufWriter<File>),
    GzFile(BlockGzWriter<BufWriter<File>>),
    GzStdout(BlockGzWriter<BufWriter<io::Stdout>>),
    Memory(Vec<u8>),
}

/// A destination for event output.
pub struct Output {
    sink: Option<Sink>,
    name: String,
    temp: Option<PathBuf>,
    target: Option<PathBuf>,
}

impl Output {
    /// Create `path` (`-`: standard output). gzip when the name ends in `.gz`
    /// (`force_gzip` compresses standard output too).
    pub fn create(path: &str, force_gzip: bool) -> Result<Output> {
        Self::create_with_threads(path, force_gzip, 1)
    }

    /// Like [`Output::create`], compressing gzip output on `threads` threads
    /// (the bytes written do not depend on the thread count).
    pub fn create_with_threads(path: &str, force_gzip: bool, threads: usize) -> Result<Output> {
        let gz = force_gzip || path.ends_with(".gz");
        let level = flate2::Compression::new(6);
        if path == "-" {
            let out = BufWriter::with_capacity(OUTPUT_BUFFER, io::stdout());
            let sink = if gz {
                Sink::GzStdout(BlockGzWriter::new(out, level, threads))
            } else {
                Sink::Stdout(out)
            };
            return Ok(Output {
                sink: Some(sink),
                name: path.into(),
                temp: None,
                target: None,
            });
        }
        let target = PathBuf::from(path);
        // Devices and FIFOs (/dev/null, /dev/full, named pipes) are written in place:
        // renaming onto them would replace the device.
        if let Ok(meta) = std::fs::metadata(&target) {
            if !meta.is_file() {
                let file = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&target)
                    .map_err(|e| Error::io(path, e))?;
                let out = BufWriter::with_capacity(OUTPUT_BUFFER, file);
                let sink = if gz {
                    Sink::GzFile(BlockGzWriter::new(out, level, threads))
                } else {
                    Sink::File(out)
                };
                return Ok(Output {
                    sink: Some(sink),
                    name: path.into(),
                    temp: None,
                    target: None,
                });
            }
        }
        let temp = temp_name(&target);
        let file = create_temporary(&temp).map_err(|e| temporary_error(path, &temp, e))?;
        let out = BufWriter::with_capacity(OUTPUT_BUFFER, file);
        let sink = if gz {
            Sink::GzFile(BlockGzWriter::new(out, level, threads))
        } else {
            Sink::File(out)
        };
        Ok(Output {
            sink: Some(sink),
            name: path.into(),
            temp: Some(temp),
            target: Some(target),
        })
    }

    /// An in-memory output (tests, benchmarks); [`Output::commit`] returns nothing, use [`Output::into_memory`].
    pub fn memory() -> Output {
        Output {
            sink: Some(Sink::Memory(Vec::new())),
            name: "<memory>".into(),
            temp: None,
            target: None,
        }
    }

    /// The name given by the user.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Flush everything and move the file to its final name.
    pub fn commit(mut self) -> Result<()> {
        let name = self.name.clone();
        let err = |e| Error::io(name.clone(), e);
        match self.sink.take() {
            Some(Sink::Stdout(mut w)) => w.flush().map_err(err)?,
            Some(Sink::GzStdout(w)) => {
                let mut inner = w.finish().map_err(err)?;
                inner.flush().map_err(err)?;
            }
            Some(Sink::File(w)) => {
                let f = w.into_inner().map_err(|e| err(e.into_error()))?;
                f.sync_data().or_else(ignore_unsupported).map_err(err)?;
            }
            Some(Sink::GzFile(w)) => {
                let inner = w.finish().map_err(err)?;
                let f = inner.into_inner().map_err(|e| err(e.into_error()))?;
                f.sync_data().or_else(ignore_unsupported).map_err(err)?;
            }
            Some(Sink::Memory(_)) | None => {}
        }
        if let (Some(temp), Some(target)) = (self.temp.take(), self.target.take()) {
            let mut list = temporaries();
            let renamed = std::fs::rename(&temp, &target).map_err(|e| {
                let _ = std::fs::remove_file(&temp);
                Error::io(target.display().to_string(), e)
            });
            unlist(&mut list, &temp);
            renamed?;
        }
        Ok(())
    }

    /// Take the bytes written so far to a [`Output::memory`] output, leaving it empty.
    pub fn take_memory(&mut self) -> Vec<u8> {
        match self.sink.as_mut() {
            Some(Sink::Memory(v)) => std::mem::take(v),
            _ => Vec::new(),
        }
    }

    /// The bytes written to a [`Output::memory`] output.
    pub fn into_memory(mut self) -> Vec<u8> {
        match self.sink.take() {
            Some(Sink::Memory(v)) => v,
            _ => Vec::new(),
        }
    }

    fn writer(&mut self) -> io::Result<&mut dyn Write> {
        match self.sink.as_mut() {
            Some(Sink::Stdout(w)) => Ok(w),
            Some(Sink::File(w)) => Ok(w),
            Some(Sink::GzFile(w)) => Ok(w),
            Some(Sink::GzStdout(w)) => Ok(w),
            Some(Sink::Memory(w)) => Ok(w),
            None => Err(io::Error::other("output already closed")),
        }
    }
}

fn ignore_unsupported(e: io::Error) -> io::Result<()> {
    // /dev/null and some special files do not support fsync
    if e.kind() == io::ErrorKind::InvalidInput || e.kind() == io::ErrorKind::Unsupported {
        Ok(())
    } else {
        Err(e)
    }
}

/// The error of creating `temp`, the temporary file of output `path`: named
/// by the output the user gave, and a directory that does not exist said so
/// (the temporary name, an internal detail, would only puzzle).
fn temporary_error(path: &str, temp: &Path, e: io::Error) -> Error {
    let dir = temp.parent().unwrap_or(Path::new("."));
    if e.kind() == io::ErrorKind::NotFound && !dir.is_dir() {
        let message = format!(
            "cannot create it: the directory {} does not exist",
            dir.display()
        );
        return Error::io(path, io::Error::new(e.kind(), message));
    }
    let message = format!("{e} (creating its temporary file {})", temp.display());
    Error::io(path, io::Error::new(e.kind(), message))
}

fn temp_name(target: &Path) -> PathBuf {
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let base = target
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    dir.join(format!(".{base}.part-{}", std::process::id()))
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer()?.write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.writer()?.write_all(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.writer()?.flush()
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        // Not committed: drop the partial file so nothing named like the target is left.
        self.sink.take();
        if let Some(temp) = self.temp.take() {
            let mut list = temporaries();
            let _ = std::fs::remove_file(&temp);
            unlist(&mut list, &temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A temporary file is on the list for the signal cleanup exactly while it exists.
    #[test]
    fn temporary_files_are_listed_while_they_exist() {
        let dir = tempfile::tempdir().unwrap();
        for commit in [true, false] {
            let target = dir.path().join(format!("out-{commit}.hepmc2"));
            let temp = temp_name(&target);
            let mut out = Output::create(target.to_str().unwrap(), false).unwrap();
            out.write_all(b"x").unwrap();
            assert!(temp.exists() && temporaries().contains(&temp));
            if commit {
                out.commit().unwrap();
                assert!(target.exists());
            } else {
                drop(out);
                assert!(!target.exists());
            }
            assert!(!temp.exists() && !temporaries().contains(&temp));
        }
        let out = Output::create("-", false).unwrap();
        drop(out);
    }
}
