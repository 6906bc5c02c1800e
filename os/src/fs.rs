//! Files only their owner may reach: open flags std has no names for (for
//! `std::os::unix::fs::OpenOptionsExt::custom_flags`), private directories, a private atomic
//! write, and the one checked way bica reads a file it is given ([`read_input`]).

/// Refuse to open through a symbolic link in the last component (`O_NOFOLLOW`).
pub const NO_FOLLOW: i32 = libc::O_NOFOLLOW;

/// Close the descriptor when the process executes another program (`O_CLOEXEC`).
pub const CLOSE_ON_EXEC: i32 = libc::O_CLOEXEC;

/// Do not make a terminal the process's controlling terminal (`O_NOCTTY`).
pub const NO_CONTROLLING_TTY: i32 = libc::O_NOCTTY;

use std::io::{self, Read, Write};
use std::os::unix::fs::{DirBuilderExt, FileTypeExt, MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// Don't wait in `open` for a FIFO's writer (`O_NONBLOCK`); a regular file reads as usual.
pub const NO_BLOCK: i32 = libc::O_NONBLOCK;

/// A kind of input file: its name in errors, and the most bytes one may have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Input {
    /// What the file is, as an error names it ("a configuration", "a motion file").
    pub what: &'static str,
    /// Its size cap.
    pub max_bytes: u64,
}

/// What a path is, when it is not a regular file.
fn kind_of(t: std::fs::FileType) -> &'static str {
    if t.is_symlink() {
        "a symbolic link, which bica does not follow"
    } else if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else {
        "not a regular file"
    }
}

/// Reads a file bica is given (a configuration, a plan, a model, a motion file, ...): only a
/// regular file (a symlink is followed to what it names, which must be one), opened without
/// waiting for a FIFO's writer, and at most `input.max_bytes`. The errors say which of these
/// failed, so a loader that names the path around them gives the whole story.
pub fn read_input(path: &Path, input: Input) -> io::Result<Vec<u8>> {
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(NO_BLOCK | CLOSE_ON_EXEC | NO_CONTROLLING_TTY)
        .open(path)?;
    let m = f.metadata()?;
    if !m.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{}, not {} (a regular file)",
                kind_of(m.file_type()),
                input.what
            ),
        ));
    }
    let too_large = |size: u64| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "{size} bytes or more, larger than {} may be ({} bytes)",
                input.what, input.max_bytes
            ),
        )
    };
    if m.size() > input.max_bytes {
        return Err(too_large(m.size()));
    }
    // a file that grows while it is read still stops at the cap
    let mut bytes = Vec::with_capacity(m.size() as usize);
    f.take(input.max_bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > input.max_bytes {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

/// [`read_input`] of a text file.
pub fn read_input_text(path: &Path, input: Input) -> io::Result<String> {
    String::from_utf8(read_input(path, input)?).map_err(|e| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("not UTF-8 text (at byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

/// Refuses state bica will trust as its own (memories, histories) unless this user owns it and
/// no other user may change it: a file owned by the effective user and writable by nobody
/// else, in a directory owned by the effective user (or root) that nobody else may write.
pub fn check_own_state(path: &Path) -> io::Result<()> {
    let me = crate::process::effective_uid();
    let exposed = |what: &str, m: &std::fs::Metadata, why: &str| {
        io::Error::new(
            io::ErrorKind::PermissionDenied,
            format!(
                "{what} is owned by uid {} with mode {:o}: {why}, and bica trusts only its own state",
                m.uid(),
                m.mode() & 0o7777
            ),
        )
    };
    let m = std::fs::metadata(path)?;
    if m.uid() != me {
        return Err(exposed("the file", &m, "another user's"));
    }
    if m.mode() & 0o022 != 0 {
        return Err(exposed("the file", &m, "other users may change it"));
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let d = std::fs::metadata(dir)?;
    if d.uid() != me && d.uid() != 0 {
        return Err(exposed("its directory", &d, "another user's"));
    }
    if d.mode() & 0o022 != 0 {
        return Err(exposed(
            "its directory",
            &d,
            "other users may replace the file",
        ));
    }
    Ok(())
}

/// Makes `dir` bica's private output directory: created (with any missing parents) 0700, then
/// refused unless it is a directory (not a symlink to one) owned by the effective user with no
/// access for anyone else, and unless every directory above it is owned by the effective user
/// or root and writable by nobody else but for a sticky one (like /tmp), where others may not
/// rename what is ours. So nobody else can read what bica writes there, nor swap the
/// directory, or one above it, for a link to somewhere of their choosing.
pub fn private_output_dir(dir: &Path) -> io::Result<()> {
    // made only where nothing is: a link is refused below, never followed to make a directory
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => create_private_dir_all(dir)?,
        Err(e) => return Err(e),
        Ok(_) => {}
    }
    let me = crate::process::effective_uid();
    let refuse = |p: &Path, why: String| {
        io::Error::new(
            io::ErrorKind::PermissionDenied,
            format!(
                "{}: {why}; bica writes only where no other user can reach",
                p.display()
            ),
        )
    };
    let m = std::fs::symlink_metadata(dir)?;
    if !m.is_dir() {
        return Err(refuse(
            dir,
            format!("{}, not a directory", kind_of(m.file_type())),
        ));
    }
    if m.uid() != me {
        return Err(refuse(
            dir,
            format!("owned by uid {}, not by uid {me}", m.uid()),
        ));
    }
    if m.mode() & 0o077 != 0 {
        return Err(refuse(
            dir,
            format!("mode {:o} lets other users in", m.mode() & 0o7777),
        ));
    }
    let absolute = std::path::absolute(dir)?;
    for parent in absolute.ancestors().skip(1) {
        let p = std::fs::metadata(parent)?;
        if p.uid() != me && p.uid() != 0 {
            return Err(refuse(parent, format!("owned by uid {}", p.uid())));
        }
        let sticky = p.mode() & 0o1000 != 0;
        if p.mode() & 0o022 != 0 && !sticky {
            return Err(refuse(
                parent,
                format!(
                    "mode {:o} lets other users replace what is in it",
                    p.mode() & 0o7777
                ),
            ));
        }
    }
    Ok(())
}

/// Creates `dir` and any missing parents with mode 0700 (what exists already is left as it is).
pub fn create_private_dir_all(dir: &Path) -> io::Result<()> {
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
}

/// Replaces `path` with `bytes` atomically and privately: its directory is created 0700 if
/// missing; the bytes go to `<path>.tmp`, created new with mode 0600 and never through a
/// symlink (a stale one is removed first; anything that appears there since makes it fail), are
/// synced, and the file is renamed over `path`; then the directory is synced.
pub fn write_private_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    create_private_dir_all(dir)?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    match std::fs::remove_file(&tmp) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(e),
        _ => {}
    }
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .custom_flags(NO_FOLLOW | CLOSE_ON_EXEC)
        .open(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    drop(f);
    std::fs::rename(&tmp, path)?;
    std::fs::File::open(dir).and_then(|d| d.sync_all())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn a_private_write_is_0600_in_a_0700_directory_and_follows_no_planted_link() {
        let scratch = tempfile::tempdir().unwrap();
        let base = scratch.path().to_owned();
        let victim = base.join("victim");
        std::fs::write(&victim, "keep me").unwrap();
        let file = base.join("state/data");
        create_private_dir_all(&base.join("state")).unwrap();
        // a link planted at the temporary name, and one at the file itself
        std::os::unix::fs::symlink(&victim, base.join("state/data.tmp")).unwrap();
        std::os::unix::fs::symlink(&victim, &file).unwrap();
        write_private_atomically(&file, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        let meta = std::fs::symlink_metadata(&file).unwrap();
        assert!(meta.is_file(), "the link was replaced by the file");
        assert_eq!(meta.permissions().mode() & 0o777, 0o600);
        assert_eq!(std::fs::read(&file).unwrap(), b"new");
        let dir = std::fs::metadata(base.join("state")).unwrap();
        assert_eq!(dir.permissions().mode() & 0o777, 0o700);
        // a new directory tree is private too
        write_private_atomically(&base.join("a/b/c"), b"x").unwrap();
        let a = std::fs::metadata(base.join("a")).unwrap();
        assert_eq!(a.permissions().mode() & 0o777, 0o700);
    }

    const SMALL: Input = Input {
        what: "a test file",
        max_bytes: 16,
    };

    #[test]
    fn an_input_is_a_regular_file_within_its_cap() {
        let dir = tempfile::tempdir().unwrap();
        let ok = dir.path().join("ok");
        std::fs::write(&ok, "hello").unwrap();
        assert_eq!(read_input_text(&ok, SMALL).unwrap(), "hello");
        // a link to a regular file is followed
        std::os::unix::fs::symlink(&ok, dir.path().join("link")).unwrap();
        assert_eq!(
            read_input(&dir.path().join("link"), SMALL).unwrap(),
            b"hello"
        );
        // larger than the cap
        let big = dir.path().join("big");
        std::fs::write(&big, [b'x'; 17]).unwrap();
        let e = read_input(&big, SMALL).unwrap_err().to_string();
        assert!(
            e.contains("larger than a test file may be (16 bytes)"),
            "{e}"
        );
        // a directory, and a link to /dev/zero, refused without reading
        let e = read_input(dir.path(), SMALL).unwrap_err().to_string();
        assert!(e.contains("a directory, not a test file"), "{e}");
        std::os::unix::fs::symlink("/dev/zero", dir.path().join("zero")).unwrap();
        let e = read_input(&dir.path().join("zero"), SMALL)
            .unwrap_err()
            .to_string();
        assert!(e.contains("a character device"), "{e}");
        // not text
        std::fs::write(&ok, [0xff, 0xfe]).unwrap();
        let e = read_input_text(&ok, SMALL).unwrap_err().to_string();
        assert!(e.contains("not UTF-8"), "{e}");
    }

    /// A FIFO with no writer: `open` would wait for one forever (and a daemon that waits there
    /// never reaches its signal handling).
    #[test]
    fn a_fifo_is_refused_at_once_rather_than_waited_on() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        let status = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(status.success());
        let (tx, rx) = std::sync::mpsc::channel();
        let path = fifo.clone();
        std::thread::spawn(move || {
            let _ = tx.send(read_input(&path, SMALL).map_err(|e| e.to_string()));
        });
        let got = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("read_input waited on the FIFO");
        let e = got.unwrap_err();
        assert!(e.contains("a FIFO, not a test file"), "{e}");
    }

    /// Whether this process may give files away (root may): the ownership tests need it.
    fn may_chown() -> bool {
        crate::process::effective_uid() == 0
    }

    #[test]
    fn state_another_user_owns_or_may_change_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("state");
        std::fs::write(&f, "x").unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
        std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o700)).unwrap();
        check_own_state(&f).unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o666)).unwrap();
        let e = check_own_state(&f).unwrap_err().to_string();
        assert!(e.contains("other users may change it"), "{e}");
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
        std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o777)).unwrap();
        let e = check_own_state(&f).unwrap_err().to_string();
        assert!(e.contains("its directory"), "{e}");
        std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o700)).unwrap();
        if may_chown() {
            std::os::unix::fs::chown(&f, Some(65534), Some(65534)).unwrap();
            let e = check_own_state(&f).unwrap_err().to_string();
            assert!(e.contains("owned by uid 65534"), "{e}");
        }
    }

    #[test]
    fn a_private_output_directory_and_every_one_above_it_is_out_of_others_reach() {
        let scratch = tempfile::tempdir().unwrap();
        let base = scratch.path();
        std::fs::set_permissions(base, std::fs::Permissions::from_mode(0o755)).unwrap();
        let out = base.join("a/b/out");
        private_output_dir(&out).unwrap();
        assert_eq!(
            std::fs::metadata(&out).unwrap().permissions().mode() & 0o777,
            0o700
        );
        // again: what exists is checked, not remade
        private_output_dir(&out).unwrap();
        // a parent others may write in (not sticky): they could swap `out` for a link
        std::fs::set_permissions(base.join("a"), std::fs::Permissions::from_mode(0o777)).unwrap();
        let e = private_output_dir(&out).unwrap_err().to_string();
        assert!(e.contains("lets other users replace"), "{e}");
        // sticky, as /tmp is: others may not rename what is ours
        std::fs::set_permissions(base.join("a"), std::fs::Permissions::from_mode(0o1777)).unwrap();
        private_output_dir(&out).unwrap();
        std::fs::set_permissions(base.join("a"), std::fs::Permissions::from_mode(0o755)).unwrap();
        // the directory itself open to others
        std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o755)).unwrap();
        let e = private_output_dir(&out).unwrap_err().to_string();
        assert!(e.contains("lets other users in"), "{e}");
        // a link where the directory should be
        let real = base.join("real");
        std::fs::create_dir(&real).unwrap();
        std::os::unix::fs::symlink(&real, base.join("a/b/link")).unwrap();
        let e = private_output_dir(&base.join("a/b/link"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("a symbolic link"), "{e}");
        if may_chown() {
            std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o700)).unwrap();
            std::os::unix::fs::chown(&out, Some(65534), Some(65534)).unwrap();
            let e = private_output_dir(&out).unwrap_err().to_string();
            assert!(e.contains("owned by uid 65534"), "{e}");
            std::os::unix::fs::chown(base.join("a"), Some(65534), Some(65534)).unwrap();
            let e = private_output_dir(&base.join("a/b/new"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("owned by uid 65534"), "{e}");
        }
    }
}
