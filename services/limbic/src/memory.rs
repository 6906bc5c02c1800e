//! The memories that survive a restart: procedural (the basal ganglia's values), emotional (the
//! amygdala's input gains) and episodic (the hippocampus's map prototypes), in one file.
//!
//! The file: the magic `BICAMEM1`, a little-endian header of shapes (amygdala cells, map units,
//! map dimension), the values (f32, f32, f64), and a CRC-32 of everything before it. It is
//! written to a temporary file, synced, renamed over the old one and the directory synced, so
//! a crash leaves the old file or the new one, never half of one. A file that is truncated,
//! corrupt, or shaped for other parameters is refused with the reason; the daemon then sets
//! it aside (renamed, not deleted) and starts with empty memories.

use std::fs;
use std::path::{Path, PathBuf};

use thiserror::Error;

const MAGIC: &[u8; 8] = b"BICAMEM1";

/// The three memories.
#[derive(Debug, Clone, PartialEq)]
pub struct Memories {
    /// Procedural: value per state (4) and gesture (7).
    pub procedural: [[f32; 7]; 4],
    /// Emotional: input gain per cell of the amygdala's `amygdala_cells` x `amygdala_cells`
    /// plane.
    pub emotional: Vec<f32>,
    /// Cells along each axis of the amygdala's plane.
    pub amygdala_cells: usize,
    /// Episodic: the map's prototypes, `som_units` x `som_dim`.
    pub episodic: Vec<f64>,
    /// Units of the map.
    pub som_units: usize,
    /// Dimension of each prototype.
    pub som_dim: usize,
}

/// Why a memory file was refused.
#[derive(Debug, Error)]
pub enum MemoryError {
    /// Reading or writing failed.
    #[error("memory file {path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
    /// The bytes are not a memory file, or are damaged.
    #[error("memory file {path} is corrupt: {why}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// A file bica must not take as its memories, nor replace: another user's, one others may
    /// change, one in a directory others may change, or no regular file at all.
    #[error("memory file {path}: {error}")]
    Untrusted {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        error: std::io::Error,
    },
    /// A sound file made for other parameters.
    #[error("memory file {path} does not fit the configuration: {why}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What differs.
        why: String,
    },
}

impl Memories {
    /// Empty memories of the given shapes (zero values).
    pub fn empty(amygdala_cells: usize, som_units: usize, som_dim: usize) -> Self {
        Self {
            procedural: [[0.0; 7]; 4],
            emotional: vec![0.0; amygdala_cells * amygdala_cells],
            amygdala_cells,
            episodic: vec![0.0; som_units * som_dim],
            som_units,
            som_dim,
        }
    }

    /// The file's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(
            8 + 24 + 4 * 28 + 4 * self.emotional.len() + 8 * self.episodic.len() + 4,
        );
        out.extend_from_slice(MAGIC);
        for n in [self.amygdala_cells, self.som_units, self.som_dim] {
            out.extend_from_slice(&(n as u64).to_le_bytes());
        }
        for v in self.procedural.iter().flatten().chain(&self.emotional) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in &self.episodic {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Memories from a file's bytes (`path` names it in errors).
    pub fn decode(bytes: &[u8], path: &Path) -> Result<Self, MemoryError> {
        let corrupt = |why: String| MemoryError::Corrupt {
            path: path.to_owned(),
            why,
        };
        if bytes.len() < MAGIC.len() + 24 + 4 || &bytes[..8] != MAGIC {
            return Err(corrupt(
                "not a bica memory file (no BICAMEM1 header)".into(),
            ));
        }
        let (body, crc) = bytes.split_at(bytes.len() - 4);
        let stored = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
        if crc32fast::hash(body) != stored {
            return Err(corrupt("checksum mismatch (truncated or damaged)".into()));
        }
        let word = |at: usize| u64::from_le_bytes(body[at..at + 8].try_into().expect("8 bytes"));
        let (cells, units, dim) = (word(8), word(16), word(24));
        let sizes = (|| {
            let emotional = usize::try_from(cells.checked_mul(cells)?).ok()?;
            let episodic = usize::try_from(units.checked_mul(dim)?).ok()?;
            let len = 32usize
                .checked_add(4 * 28)?
                .checked_add(emotional.checked_mul(4)?)?
                .checked_add(episodic.checked_mul(8)?)?;
            Some((emotional, episodic, len))
        })();
        let Some((emotional, episodic, len)) = sizes.filter(|s| s.2 == body.len()) else {
            return Err(corrupt(format!(
                "its shapes ({cells} cells, {units} x {dim} map) do not match its length"
            )));
        };
        let f32_at = |i: usize| f32::from_le_bytes(body[i..i + 4].try_into().expect("4 bytes"));
        let mut procedural = [[0.0f32; 7]; 4];
        for (k, v) in procedural.iter_mut().flatten().enumerate() {
            *v = f32_at(32 + 4 * k);
        }
        let start = 32 + 4 * 28;
        let emotional: Vec<f32> = (0..emotional).map(|k| f32_at(start + 4 * k)).collect();
        let start = start + 4 * emotional.len();
        let episodic: Vec<f64> = (0..episodic)
            .map(|k| {
                let at = start + 8 * k;
                f64::from_le_bytes(body[at..at + 8].try_into().expect("8 bytes"))
            })
            .collect();
        debug_assert_eq!(start + 8 * episodic.len(), len);
        let finite = procedural
            .iter()
            .flatten()
            .chain(&emotional)
            .all(|v| v.is_finite())
            && episodic.iter().all(|v| v.is_finite());
        if !finite {
            return Err(corrupt(
                "it holds values that are not finite numbers".into(),
            ));
        }
        Ok(Self {
            procedural,
            emotional,
            amygdala_cells: cells as usize,
            episodic,
            som_units: units as usize,
            som_dim: dim as usize,
        })
    }

    /// Whether these memories fit a configuration's shapes; the reason if not.
    pub fn check_shape(
        &self,
        amygdala_cells: usize,
        som_units: usize,
        som_dim: usize,
        path: &Path,
    ) -> Result<(), MemoryError> {
        let (want, have) = (
            (amygdala_cells, som_units, som_dim),
            (self.amygdala_cells, self.som_units, self.som_dim),
        );
        if want == have {
            return Ok(());
        }
        Err(MemoryError::Mismatch {
            path: path.to_owned(),
            why: format!(
                "saved for a {}-cell amygdala and a {} x {} map, configured {}, {} x {}",
                have.0, have.1, have.2, want.0, want.1, want.2
            ),
        })
    }
}

/// Writes `memories` to `path` atomically: a temporary file beside it, synced, renamed over it,
/// the directory synced. Directories it creates are 0700, the file 0600; the temporary file is
/// created new (a stale one, or a symlink planted in its place, is removed, never followed),
/// and the rename replaces a symlink at `path` rather than write through it.
pub fn save(path: &Path, memories: &Memories) -> Result<(), MemoryError> {
    bica_os::fs::write_private_atomically(path, &memories.encode()).map_err(|source| {
        MemoryError::Io {
            path: path.to_owned(),
            error: source,
        }
    })
}

/// The largest memory file bica reads (the default configuration's is about 60 kB).
const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// The memories in `path`; `Ok(None)` when there is no file yet. Only this user's own state is
/// read: a file another user owns or may change, in a directory others may change, or that is
/// no regular file, is [`MemoryError::Untrusted`] (never loaded, and never to be replaced).
pub fn load(path: &Path) -> Result<Option<Memories>, MemoryError> {
    let untrusted = |source| MemoryError::Untrusted {
        path: path.to_owned(),
        error: source,
    };
    match fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(untrusted(source)),
        Ok(_) => {}
    }
    bica_os::fs::check_own_state(path).map_err(untrusted)?;
    let input = bica_os::fs::Input {
        what: "a memory file",
        max_bytes: MAX_FILE_BYTES,
    };
    let bytes = bica_os::fs::read_input(path, input).map_err(untrusted)?;
    Memories::decode(&bytes, path).map(Some)
}

/// Moves a refused file out of the way (`<path>.rejected-<unix seconds>`, with `-2`, `-3`, ...
/// added when that name is taken), so that it is kept for a look but never loaded again;
/// returns where it went. An earlier rejected file is never overwritten: the new name is
/// claimed with a hard link, which fails rather than replace anything, and only then is the
/// old name removed.
pub fn set_aside(path: &Path) -> Result<PathBuf, MemoryError> {
    /// Names tried per second before giving up (a loop that rejects a file this often is
    /// broken in another way).
    const TRIES: u32 = 1000;
    let io = |source| MemoryError::Io {
        path: path.to_owned(),
        error: source,
    };
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    for n in 1..=TRIES {
        let mut to = path.as_os_str().to_owned();
        to.push(format!(".rejected-{secs}"));
        if n > 1 {
            to.push(format!("-{n}"));
        }
        let to = PathBuf::from(to);
        match fs::hard_link(path, &to) {
            Ok(()) => {
                fs::remove_file(path).map_err(io)?;
                return Ok(to);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(io(e)),
        }
    }
    Err(io(std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        format!("{TRIES} files were already set aside in second {secs}"),
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Memories {
        let mut m = Memories::empty(5, 3, 4);
        m.procedural[1][2] = 0.75;
        m.procedural[3][6] = -1.5;
        m.emotional[7] = 0.25;
        m.episodic[11] = 0.125;
        m
    }

    fn dir() -> PathBuf {
        tempfile::Builder::new()
            .prefix("bica-memory-test-")
            .tempdir()
            .unwrap()
            .keep()
    }

    #[test]
    fn memories_survive_a_save_and_a_load() {
        let d = dir();
        let path = d.join("limbic.mem");
        assert!(load(&path).unwrap().is_none(), "no file yet");
        save(&path, &sample()).unwrap();
        assert_eq!(load(&path).unwrap(), Some(sample()));
        assert!(
            !d.join("limbic.mem.tmp").exists(),
            "no temporary left behind"
        );
        // a second save replaces the first
        let mut changed = sample();
        changed.emotional[0] = 1.0;
        save(&path, &changed).unwrap();
        assert_eq!(load(&path).unwrap(), Some(changed));
        fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn damaged_files_are_refused_with_the_reason() {
        let p = Path::new("m");
        let good = sample().encode();
        // every truncation, and a flipped bit anywhere
        for cut in [0, 7, 8, 40, good.len() - 1] {
            let e = Memories::decode(&good[..cut], p).unwrap_err();
            assert!(matches!(e, MemoryError::Corrupt { .. }), "cut {cut}: {e}");
        }
        for at in [3, 12, 40, good.len() / 2, good.len() - 2] {
            let mut bad = good.clone();
            bad[at] ^= 0x10;
            let e = Memories::decode(&bad, p).unwrap_err();
            assert!(matches!(e, MemoryError::Corrupt { .. }), "bit at {at}: {e}");
        }
        // shapes that claim more than the file holds, with a valid checksum
        let mut lying = good[..good.len() - 4].to_vec();
        lying[8..16].copy_from_slice(&u64::MAX.to_le_bytes());
        let crc = crc32fast::hash(&lying);
        lying.extend_from_slice(&crc.to_le_bytes());
        let e = Memories::decode(&lying, p).unwrap_err().to_string();
        assert!(e.contains("do not match its length"), "{e}");
        // a NaN, checksummed
        let mut nan = sample();
        nan.emotional[1] = f32::NAN;
        let e = Memories::decode(&nan.encode(), p).unwrap_err().to_string();
        assert!(e.contains("not finite"), "{e}");
    }

    #[test]
    fn a_file_for_other_parameters_is_a_mismatch_and_can_be_set_aside() {
        let d = dir();
        let path = d.join("limbic.mem");
        save(&path, &sample()).unwrap();
        let m = load(&path).unwrap().unwrap();
        let e = m.check_shape(101, 3, 4, &path).unwrap_err();
        assert!(matches!(e, MemoryError::Mismatch { .. }), "{e}");
        assert!(e.to_string().contains("5-cell amygdala"), "{e}");
        m.check_shape(5, 3, 4, &path).unwrap();
        let moved = set_aside(&path).unwrap();
        assert!(!path.exists() && moved.exists());
        assert!(load(&path).unwrap().is_none());
        fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn a_save_writes_through_no_planted_symlink_and_only_its_owner_may_read_it() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir();
        let victim = d.join("victim");
        fs::write(&victim, b"precious").unwrap();
        let path = d.join("state/limbic.mem");
        fs::create_dir_all(d.join("state")).unwrap();
        std::os::unix::fs::symlink(&victim, d.join("state/limbic.mem.tmp")).unwrap();
        save(&path, &sample()).unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        assert_eq!(load(&path).unwrap(), Some(sample()));
        let mode = fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600, "{mode:o}");
        // a symlink at the file itself is replaced, not written through
        fs::remove_file(&path).unwrap();
        std::os::unix::fs::symlink(&victim, &path).unwrap();
        save(&path, &sample()).unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        assert!(!fs::symlink_metadata(&path).unwrap().is_symlink());
        // a directory it creates is its owner's only
        let fresh = d.join("new/deeper/limbic.mem");
        save(&fresh, &sample()).unwrap();
        let mode = fs::metadata(d.join("new/deeper"))
            .unwrap()
            .permissions()
            .mode()
            & 0o777;
        assert_eq!(mode, 0o700, "{mode:o}");
        fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn rejections_within_one_second_keep_every_file() {
        let d = dir();
        let path = d.join("limbic.mem");
        let mut moved = Vec::new();
        for k in 0..3u8 {
            fs::write(&path, [k; 5]).unwrap();
            moved.push(set_aside(&path).unwrap());
            assert!(!path.exists());
        }
        // quicker than a second apart (or else across a second boundary): three names, each
        // with the bytes it was given
        for (k, to) in moved.iter().enumerate() {
            assert_eq!(fs::read(to).unwrap(), [k as u8; 5], "{}", to.display());
            assert!(
                to.file_name()
                    .unwrap()
                    .to_string_lossy()
                    .starts_with("limbic.mem.rejected-"),
                "{}",
                to.display()
            );
        }
        assert_ne!(moved[0], moved[1]);
        assert_ne!(moved[1], moved[2]);
        assert_ne!(moved[0], moved[2]);
        fs::remove_dir_all(d).unwrap();
    }

    /// Issue 25's probe: memories were loaded from a file another user owns (crafted values,
    /// a valid CRC); a directory at the path was "starting empty", then left a `.tmp` behind.
    #[test]
    fn only_this_users_own_memory_file_is_loaded() {
        use std::os::unix::fs::PermissionsExt;
        let d = tempfile::tempdir().unwrap();
        std::fs::set_permissions(d.path(), std::fs::Permissions::from_mode(0o700)).unwrap();
        let path = d.path().join("limbic.mem");
        save(&path, &sample()).unwrap();
        assert_eq!(load(&path).unwrap(), Some(sample()));
        let untrusted = |e: MemoryError| match e {
            MemoryError::Untrusted { error, .. } => error.to_string(),
            other => panic!("{other}"),
        };
        // others may change it
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o666)).unwrap();
        let why = untrusted(load(&path).unwrap_err());
        assert!(why.contains("other users may change it"), "{why}");
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
        // in a directory others may change
        std::fs::set_permissions(d.path(), std::fs::Permissions::from_mode(0o777)).unwrap();
        let why = untrusted(load(&path).unwrap_err());
        assert!(why.contains("its directory"), "{why}");
        std::fs::set_permissions(d.path(), std::fs::Permissions::from_mode(0o700)).unwrap();
        // another user's, 0644 as the probe left it
        if bica_os::process::effective_uid() == 0 {
            std::os::unix::fs::chown(&path, Some(65534), Some(65534)).unwrap();
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
            let why = untrusted(load(&path).unwrap_err());
            assert!(why.contains("owned by uid 65534"), "{why}");
        }
        // a directory where the file should be
        let there = d.path().join("dir.mem");
        std::fs::create_dir(&there).unwrap();
        std::fs::set_permissions(&there, std::fs::Permissions::from_mode(0o700)).unwrap();
        let why = untrusted(load(&there).unwrap_err());
        assert!(why.contains("a directory, not a memory file"), "{why}");
    }
}
