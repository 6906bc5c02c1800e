//! Reading a configuration: the embedded default, a user file merged over it, and validation.

use std::path::Path;

use crate::error::{ConfigError, Problem};
use crate::model::SystemConfig;
use crate::validate;

/// The embedded default configuration.
pub const DEFAULT_TOML: &str = include_str!("../default.toml");

/// The embedded default, validated.
pub fn load_default() -> Result<SystemConfig, ConfigError> {
    load_str("<embedded default>", "")
}

/// The embedded default with the file at `path` merged over it, validated.
pub fn load(path: &Path) -> Result<SystemConfig, ConfigError> {
    let file = path.display().to_string();
    let text = bica_os::fs::read_input_text(
        path,
        bica_os::fs::Input {
            what: "a configuration",
            max_bytes: 1024 * 1024,
        },
    )
    .map_err(|source| ConfigError::Read {
        file: file.clone(),
        error: source,
    })?;
    load_str(&file, &text)
}

/// The embedded default with `text` (the content of `file`) merged over it, validated.
pub fn load_str(file: &str, text: &str) -> Result<SystemConfig, ConfigError> {
    let mut merged = parse(file, DEFAULT_TOML)?;
    let overlay = parse(file, text)?;
    merge(&mut merged, overlay);

    let mut config: SystemConfig = serde_path_to_error::deserialize(toml::Value::Table(merged))
        .map_err(|e| ConfigError::Invalid {
            file: file.to_owned(),
            problems: vec![shape(&e)],
        })?;
    for (short, stream) in &mut config.streams {
        if stream.service.is_empty()
            && let Some(name) = bica_shm_types::services::default_service(short)
        {
            stream.service = name.to_owned();
        }
    }

    if config.ipc.root.is_empty() {
        match crate::paths::default_ipc_root() {
            Ok(root) => config.ipc.root = root,
            Err(why) => {
                return Err(ConfigError::Invalid {
                    file: file.to_owned(),
                    problems: vec![Problem {
                        key: "ipc.root".into(),
                        problem: why,
                        allowed: "an absolute directory path owned by you".into(),
                    }],
                });
            }
        }
    }

    let problems = validate::check(&config);
    if problems.is_empty() {
        Ok(config)
    } else {
        Err(ConfigError::Invalid {
            file: file.to_owned(),
            problems,
        })
    }
}

fn parse(file: &str, text: &str) -> Result<toml::Table, ConfigError> {
    text.parse::<toml::Table>()
        .map_err(|e| ConfigError::Syntax {
            file: file.to_owned(),
            message: e.to_string(),
        })
}

/// Overlays `overlay` on `base`: tables merge key by key, any other value replaces.
fn merge(base: &mut toml::Table, overlay: toml::Table) {
    for (key, value) in overlay {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

/// Turns a serde error into a problem naming the full key path.
fn shape(e: &serde_path_to_error::Error<toml::de::Error>) -> Problem {
    // The path already ends in the offending key, unknown keys included.
    let key = e.path().to_string();
    // toml appends "in `<table>`" on a second line; the key path already says where.
    let message = e.inner().to_string();
    let message = message
        .split("\nin `")
        .next()
        .unwrap_or_default()
        .trim()
        .to_owned();
    let (problem, allowed) = match message.split_once(", expected ") {
        Some((p, a)) => (p.to_owned(), a.to_owned()),
        None => (message, String::new()),
    };
    Problem {
        key,
        problem,
        allowed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_default_is_valid() {
        let c = load_default().expect("default must load");
        assert!(c.daemons.contains_key("kinect"));
        assert!(c.stream("kinect").is_ok());
    }

    #[test]
    fn the_default_ipc_root_is_private_to_the_user_not_in_tmp() {
        let root = load_default().unwrap().ipc.root;
        if crate::paths::effective_uid() == 0 {
            assert_eq!(root, "/run/bica/iceoryx2/");
        } else if let Some(xdg) = std::env::var_os("XDG_RUNTIME_DIR") {
            assert!(root.starts_with(&*xdg.to_string_lossy()), "{root}");
        }
        assert!(!root.starts_with("/tmp"), "{root}");
        // an explicit root is kept
        let own = load_str("x.toml", "[ipc]\nroot = \"/srv/bica-ipc/\"\n").unwrap();
        assert_eq!(own.ipc.root, "/srv/bica-ipc/");
    }

    #[test]
    fn stream_services_default_to_the_shared_constants() {
        let c = load_default().unwrap();
        for (short, name) in bica_shm_types::services::STREAMS {
            assert_eq!(
                c.stream(short).map(|s| s.service.as_str()),
                Ok(*name),
                "streams.{short}"
            );
        }
        let renamed = load_str("x.toml", "[streams.kinect]\nservice = \"lab/kinect\"\n").unwrap();
        assert_eq!(renamed.stream("kinect").unwrap().service, "lab/kinect");
    }

    #[test]
    fn an_unknown_stream_is_named_with_the_configured_ones() {
        let e = load_default()
            .unwrap()
            .stream("nope")
            .unwrap_err()
            .to_string();
        assert!(e.contains("[streams.nope]") && e.contains("kinect"), "{e}");
    }

    #[test]
    fn a_user_file_overrides_single_keys() {
        let c = load_str("x.toml", "[daemons.kinect]\npriority = 45\n").unwrap();
        assert_eq!(c.daemons["kinect"].priority, 45);
        // untouched keys keep their defaults
        assert_eq!(c.daemons["kinect"].period_us, 33333);
    }

    #[test]
    fn a_misspelt_key_is_named_with_its_full_path() {
        let e = load_str("x.toml", "[daemons.kinect]\nperod_us = 10\n").unwrap_err();
        let p = &e.problems()[0];
        assert_eq!(p.key, "daemons.kinect.perod_us");
        assert!(p.allowed.contains("period_us"), "{p}");
        assert!(!p.allowed.contains('\n'), "one line per problem: {p:?}");
        assert!(e.to_string().starts_with("x.toml: "), "{e}");
    }

    #[test]
    fn a_wrong_type_is_named() {
        let e = load_str("x.toml", "[daemons.kinect]\nperiod_us = \"fast\"\n").unwrap_err();
        assert_eq!(e.problems()[0].key, "daemons.kinect.period_us");
    }

    #[test]
    fn a_wrong_enum_value_lists_the_allowed_ones() {
        let e = load_str("x.toml", "[daemons.kinect]\nsched = \"rr\"\n").unwrap_err();
        let p = &e.problems()[0];
        assert_eq!(p.key, "daemons.kinect.sched");
        assert!(
            p.allowed.contains("fifo") && p.allowed.contains("other"),
            "{p}"
        );
    }

    #[test]
    fn broken_toml_is_a_syntax_error_with_a_line() {
        let e = load_str("x.toml", "[daemons.kinect\n").unwrap_err();
        assert!(matches!(e, ConfigError::Syntax { .. }));
        assert!(e.to_string().contains("line 1"), "{e}");
    }
}
