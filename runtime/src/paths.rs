//! Where bica keeps state that outlives a run (memories, virtual servos' EEPROMs), and who it
//! runs as.

use std::path::PathBuf;

/// `$XDG_STATE_HOME/bica`, else `~/.local/state/bica`, else `/var/lib/bica` for root (`./bica`
/// for anyone else).
pub fn state_dir() -> PathBuf {
    std::env::var_os("XDG_STATE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/state")))
        .unwrap_or_else(|| fallback_state_home(effective_uid()))
        .join("bica")
}

/// Where state goes without `XDG_STATE_HOME` and `HOME` (a bare service environment): root's in
/// `/var/lib`, anyone else's in the current directory; never a shared directory such as /tmp,
/// where another user could plant the directory first.
fn fallback_state_home(uid: u32) -> PathBuf {
    if uid == 0 {
        PathBuf::from("/var/lib")
    } else {
        PathBuf::from(".")
    }
}

/// The user this process acts as (owner of everything it creates).
pub fn effective_uid() -> u32 {
    bica_rt_config::effective_uid()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_a_home_state_never_goes_to_a_shared_directory() {
        assert_eq!(fallback_state_home(0), PathBuf::from("/var/lib"));
        assert_eq!(fallback_state_home(1000), PathBuf::from("."));
    }
}
