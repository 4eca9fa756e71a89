//! Files that are never left half-written: write a temporary file in the target's folder, fsync it,
//! then rename it over the target (and fsync the folder). A failure at any point leaves the previous
//! file untouched and removes the temporary.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file being written; becomes visible at `target` only on [`AtomicFile::commit`].
pub struct AtomicFile {
    target: PathBuf,
    temporary: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Start writing `target` (its folder must exist).
    pub fn create(target: impl AsRef<Path>) -> io::Result<Self> {
        let target = target.as_ref().to_path_buf();
        let folder = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target
            .file_name()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "no file name"))?
            .to_string_lossy()
            .into_owned();
        let temporary = folder.join(format!(".{name}.{}.partial", std::process::id()));
        let file = File::create(&temporary)?;
        Ok(Self {
            target,
            temporary,
            writer: Some(BufWriter::new(file)),
        })
    }

    /// The buffered writer of the temporary file.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("writer present until commit")
    }

    /// Flush, fsync, rename over the target, fsync the folder.
    pub fn commit(mut self) -> io::Result<()> {
        let writer = self.writer.take().expect("commit once");
        let file = writer.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        fs::rename(&self.temporary, &self.target)?;
        if let Some(folder) = self.target.parent() {
            let folder = if folder.as_os_str().is_empty() {
                Path::new(".")
            } else {
                folder
            };
            // Best effort: not every platform can open a directory for syncing.
            if let Ok(dir) = File::open(folder) {
                let _ = dir.sync_all();
            }
        }
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.is_some() {
            self.writer = None;
            let _ = fs::remove_file(&self.temporary);
        }
    }
}

/// Write `bytes` to `target` atomically.
pub fn write_atomic(target: impl AsRef<Path>, bytes: &[u8]) -> io::Result<()> {
    let mut file = AtomicFile::create(target)?;
    file.writer().write_all(bytes)?;
    file.commit()
}

/// Format an f64 so that parsing it back gives the same bits (shortest round-trip representation).
pub fn fmt_f64(v: f64) -> String {
    let mut s = String::new();
    push_f64(&mut s, v);
    s
}

/// Append `v` as [`fmt_f64`] writes it. The shortest digits that read back as `v`, as `{:?}` lays
/// them out, found by zmij where `{:?}` writes plain decimals (0 and 1e-4 ≤ |v| < 1e16) — about a
/// tenth of `{:?}`'s cost, which was more than a whole simulation tick's for a row of the streamed
/// traces (two avatars' motor neurons and angles, 391 numbers a tick). The two agree digit for digit
/// except at an exact tie between two shortest strings (a value with few binary digits after its
/// point, only seen from 1e10 up), where either reads back as `v`.
pub fn push_f64(out: &mut String, v: f64) {
    let a = v.abs();
    if v.is_finite() && (a == 0.0 || (1e-4..1e16).contains(&a)) {
        out.push_str(zmij::Buffer::new().format_finite(v));
    } else {
        use std::fmt::Write;
        let _ = write!(out, "{v:?}");
    }
}

/// Read a text file of at most `max` bytes (a larger one is refused before it is read).
pub fn read_text_bounded(path: &Path, max: u64) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if meta.len() > max {
        return Err(format!("larger than {} MiB", max / (1024 * 1024)));
    }
    std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_written_as_rust_debug_writes_them() {
        // the fast path (zmij) gives the shortest digits that read back as the same f64, laid out as
        // `{:?}` lays them out; outside 1e-4 ≤ |v| < 1e16 `{:?}` itself writes them
        let mut rng = 0x1234_5678_9abc_def0u64;
        let mut ties = 0;
        let mut check = |v: f64| {
            let (fast, std) = (fmt_f64(v), format!("{v:?}"));
            if v.is_nan() {
                assert_eq!(fast, std);
                return;
            }
            assert_eq!(fast.parse::<f64>().ok(), Some(v), "{fast} for {v:?}");
            if fast != std {
                // an exact tie between two shortest strings, each reading back as v
                assert_eq!(fast.len(), std.len(), "{fast} for {std}");
                if v.abs() < 1e10 {
                    ties += 1;
                }
            }
        };
        for e in -30..30 {
            for m in [1.0, 1.5, 9.99, 2.71, 7.0, 0.1 + 0.2] {
                check(m * 10f64.powi(e));
                check(-m * 10f64.powi(e));
            }
        }
        for v in [
            0.0,
            -0.0,
            1e-4,
            1e16,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::NAN,
            f64::INFINITY,
        ] {
            check(v);
            check(-v);
        }
        for _ in 0..200_000 {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let v = f64::from_bits(rng);
            if !v.is_nan() {
                check(v);
            }
            let w = (rng >> 11) as f64 / (1u64 << 53) as f64;
            for scale in [1e-4, 1e-2, 1.0, 180.0, 1e4, 1e7] {
                check(w * scale);
                check(-w * scale * 3.0);
            }
        }
        // ties need a value with few binary digits after its point: none under 1e10 here
        assert_eq!(ties, 0);
    }

    /// A fresh, empty folder for one test.
    pub(crate) fn scratch_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mimesis-unit-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn failed_write_keeps_previous_file() {
        let dir = scratch_dir("atomic");
        let path = dir.join("a.txt");
        write_atomic(&path, b"old").unwrap();
        {
            let mut f = AtomicFile::create(&path).unwrap();
            f.writer().write_all(b"new but abandoned").unwrap();
            // dropped without commit, as on an error path
        }
        assert_eq!(fs::read(&path).unwrap(), b"old");
        let leftovers: Vec<_> = fs::read_dir(&dir).unwrap().collect();
        assert_eq!(leftovers.len(), 1, "temporary removed");
        write_atomic(&path, b"new").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new");
    }

    #[test]
    fn floats_round_trip() {
        for v in [
            0.1,
            1.0 / 3.0,
            1e-300,
            0.9f64.powi(77),
            1.0,
            0.0,
            123_456_789.123_456_79,
        ] {
            assert_eq!(fmt_f64(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }
}
