//! The workspace builds what `bica run` starts: the README's `cargo build --release` builds
//! the workspace's default members only, so every daemon the embedded configuration enables
//! must be one of them, or a fresh machine's first run cannot find its binary.

#[test]
fn every_daemon_the_default_runs_is_built_by_a_plain_cargo_build() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let text = std::fs::read_to_string(format!("{root}/Cargo.toml")).unwrap();
    let manifest: toml::Value = toml::from_str(&text).unwrap();
    let members: Vec<&str> = manifest["workspace"]["default-members"]
        .as_array()
        .expect("default-members")
        .iter()
        .filter_map(|m| m.as_str())
        .collect();
    let config = bica_rt_config::load_default().unwrap();
    let mut enabled = 0;
    for (name, daemon) in &config.daemons {
        if !daemon.enabled || daemon.binary.is_some() {
            continue;
        }
        enabled += 1;
        // each daemon `bica-<name>` is the package in services/<name>
        let dir = format!("services/{name}");
        assert!(
            members.contains(&dir.as_str()),
            "daemon {name} (bica-{name}) is enabled by default but {dir} is not a default member"
        );
        let package = std::fs::read_to_string(format!("{root}/{dir}/Cargo.toml")).unwrap();
        assert!(
            package.contains(&format!("name = \"bica-{name}\"")),
            "{dir} does not build bica-{name}"
        );
    }
    assert!(enabled >= 5, "{enabled} daemons enabled");
}
