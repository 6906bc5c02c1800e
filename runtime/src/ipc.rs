//! Typed, schema-checked iceoryx2 ports for bica frames.
//!
//! A stream is a publish-subscribe service carrying one [`Frame`] type plus an event service of
//! the same name on which the publisher notifies after every send (what subscribers and deadline
//! monitors wait on). Each pub-sub service carries the attribute `bica.schema = "<type> v<N>"`;
//! a process built with another schema of the frame is refused with [`IpcError::SchemaMismatch`]
//! when it opens the service, and every received frame's header is checked again: a frame of
//! another schema (or bytes that are no frame at all) is dropped, counted and reported, never
//! read and never an error.

use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::attribute::{AttributeKey, AttributeValue};
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;

use bica_rt_config::{IpcConfig, StreamConfig};
use bica_shm_types::header::{Frame, producer_id};

use crate::clock::now_ns;

/// The iceoryx2 service flavour bica uses: iceoryx2's inter-process flavour with single-threaded
/// ports, except for one building block (see [`BicaIpc`]).
pub type Svc = BicaIpc;

/// iceoryx2's `ipc::Service` with its one world-writable resource moved into `ipc.root`.
///
/// iceoryx2 0.10 creates the global management segment (the node-id counter every node creation
/// increments) as POSIX shared memory `/dev/shm/<prefix>..._node.<version>.global_mgmt`, and
/// explicitly `fchmod`s it to 0666 (`enable_global_access(true)`; no umask or config key changes
/// that). Any local user could write into it and stop every later node creation. Here that
/// segment is a file-backed storage in `ipc.root` instead, which bica keeps private (owned by
/// the running user, mode 0700, see [`ensure_private_root`]), so the file's own 0666 mode gives
/// nobody else a way in. Every other building block is iceoryx2's own, and those create their
/// files owner-only.
#[derive(Debug, Clone)]
pub struct BicaIpc {}

type Base = ipc::Service;

impl iceoryx2::service::Service for BicaIpc {
    type StaticStorage = <Base as iceoryx2::service::Service>::StaticStorage;
    type ConfigSerializer = <Base as iceoryx2::service::Service>::ConfigSerializer;
    type PersistentDynamicStorage<T: std::fmt::Debug + Send + Sync + ZeroCopySend + 'static> =
        iceoryx2_cal::dynamic_storage::file::Storage<T>;
    type Bag = <Base as iceoryx2::service::Service>::Bag;
    type DynamicStorage<T: std::fmt::Debug + Send + Sync + ZeroCopySend + 'static> =
        <Base as iceoryx2::service::Service>::DynamicStorage<T>;
    type ServiceNameHasher = <Base as iceoryx2::service::Service>::ServiceNameHasher;
    type SharedMemory = <Base as iceoryx2::service::Service>::SharedMemory;
    type ResizableSharedMemory = <Base as iceoryx2::service::Service>::ResizableSharedMemory;
    type Connection = <Base as iceoryx2::service::Service>::Connection;
    type Event = <Base as iceoryx2::service::Service>::Event;
    type Monitoring = <Base as iceoryx2::service::Service>::Monitoring;
    type Reactor = <Base as iceoryx2::service::Service>::Reactor;
    type ArcThreadSafetyPolicy<
        T: Send + std::fmt::Debug + iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable,
    > = <Base as iceoryx2::service::Service>::ArcThreadSafetyPolicy<T>;
    type BlackboardMgmt<KeyType: Send + Sync + std::fmt::Debug + ZeroCopySend + 'static> =
        <Base as iceoryx2::service::Service>::BlackboardMgmt<KeyType>;
    type BlackboardPayload = <Base as iceoryx2::service::Service>::BlackboardPayload;
    type UniqueId = <Base as iceoryx2::service::Service>::UniqueId;
}

// The trait's methods all have defaults; iceoryx2's own flavours implement it the same way.
impl iceoryx2::service::internal::ServiceInternal<BicaIpc> for BicaIpc {}

const SCHEMA_KEY: &str = "bica.schema";

/// Why a port could not be opened or used.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// The stream was created by a process with another layout of the frame.
    #[error(
        "schema mismatch on {service}: this binary speaks {ours}, the running service carries {theirs}; rebuild and restart all bica processes from one version"
    )]
    SchemaMismatch {
        /// The service name.
        service: String,
        /// This binary's `<type> v<N>`.
        ours: String,
        /// What the service carries (as far as it can be read).
        theirs: String,
    },
    /// `ipc.root` is not a directory only the running user can reach.
    #[error("ipc.root {root}: {problem}")]
    UnsafeRoot {
        /// The configured root.
        root: String,
        /// What is wrong and what to do.
        problem: String,
    },
    /// Any other iceoryx2 failure, with the operation that failed.
    #[error("{op} on {service}: {detail}")]
    Iceoryx {
        /// What was attempted.
        op: &'static str,
        /// The service name (or node name).
        service: String,
        /// iceoryx2's error.
        detail: String,
    },
}

fn fail(op: &'static str, service: &str, e: impl std::fmt::Debug) -> IpcError {
    IpcError::Iceoryx {
        op,
        service: service.to_owned(),
        detail: format!("{e:?}"),
    }
}

/// The iceoryx2 configuration of a bica system (root directory and name prefix), after making
/// sure the root is private (see [`ensure_private_root`]).
pub fn iceoryx_config(ipc: &IpcConfig) -> Result<iceoryx2::config::Config, IpcError> {
    ensure_private_root(&ipc.root)?;
    let mut config = iceoryx2::config::Config::default();
    let root = Path::new(ipc.root.as_bytes()).map_err(|e| fail("use ipc.root", &ipc.root, e))?;
    config.global.set_root_path(&root);
    config.global.prefix =
        FileName::new(ipc.prefix.as_bytes()).map_err(|e| fail("use ipc.prefix", &ipc.prefix, e))?;
    Ok(config)
}

/// Makes sure `root` is a directory only this user can reach, creating it (mode 0700) if it is
/// missing. Refused: a root owned by another user (who could move its `nodes/` and `services/`
/// away, so that a second system starts beside a running one), a symbolic link, a root that
/// group or others can enter (bica's files inside it would be theirs to open), and a root below a
/// directory another user could rename it out of.
pub fn ensure_private_root(root: &str) -> Result<(), IpcError> {
    private_root(root, true)
}

/// What [`ensure_private_root`] would refuse of `root`, without making anything: a root that
/// does not exist yet passes (it is created private when the system starts), so `bica config
/// check` refuses exactly what `bica run` would.
pub fn check_private_root(root: &str) -> Result<(), IpcError> {
    private_root(root, false)
}

fn private_root(root: &str, create: bool) -> Result<(), IpcError> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let unsafe_root = |problem: String| IpcError::UnsafeRoot {
        root: root.to_owned(),
        problem,
    };
    // Without its trailing slash: lstat("dir/") would follow a symlink `dir`.
    let path: std::path::PathBuf = std::path::Path::new(root).components().collect();
    let path = path.as_path();
    if !path.is_absolute() {
        return Err(unsafe_root("is not an absolute path".into()));
    }
    let me = crate::paths::effective_uid();
    // Every existing ancestor must be immune to other users: owned by root or us, and not
    // writable by anyone else unless sticky (as /tmp is: there only an entry's owner may rename it).
    for dir in path.ancestors().skip(1) {
        let Ok(meta) = std::fs::symlink_metadata(dir) else {
            continue;
        };
        let mode = meta.permissions().mode();
        let foreign = meta.uid() != 0 && meta.uid() != me;
        let open = mode & 0o022 != 0 && mode & 0o1000 == 0 && !meta.file_type().is_symlink();
        if foreign || open {
            return Err(unsafe_root(format!(
                "its parent {} is {} (mode {:04o}): another user could replace the root; choose an ipc.root below directories only you or root can change",
                dir.display(),
                if foreign {
                    format!("owned by uid {}", meta.uid())
                } else {
                    "writable by other users".to_owned()
                },
                mode & 0o7777
            )));
        }
    }
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && !create => return Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::DirBuilder::new()
                .recursive(true)
                .mode(0o700)
                .create(path)
                .map_err(|e| {
                    unsafe_root(format!(
                        "cannot be created: {e}; create it yourself (mode 700) or set ipc.root to a directory you own"
                    ))
                })?;
            std::fs::symlink_metadata(path)
                .map_err(|e| unsafe_root(format!("cannot be read: {e}")))?
        }
        Err(e) => return Err(unsafe_root(format!("cannot be read: {e}"))),
    };
    if meta.file_type().is_symlink() {
        return Err(unsafe_root(
            "is a symbolic link; bica follows none: set ipc.root to the real directory".into(),
        ));
    }
    if !meta.is_dir() {
        return Err(unsafe_root("is not a directory".into()));
    }
    if meta.uid() != me {
        return Err(unsafe_root(format!(
            "is owned by uid {}, not by this user (uid {me}): its owner could move bica's node and service files away (and let a second system start beside a running one); remove it or set ipc.root to a directory you own",
            meta.uid()
        )));
    }
    let mode = meta.permissions().mode() & 0o7777;
    if mode & 0o077 != 0 {
        return Err(unsafe_root(format!(
            "has mode {mode:04o}: other users can reach bica's shared-memory files and sockets in it; `chmod 700 {root}` or set ipc.root to a private directory"
        )));
    }
    Ok(())
}

/// A node of a bica system, through which a process opens its ports.
pub struct Ipc {
    node: Node<Svc>,
    producer: u32,
}

impl Ipc {
    /// Creates the node `name` in the system configured by `ipc`. iceoryx2's own signal handling
    /// is off: bica processes handle SIGINT and SIGTERM themselves.
    pub fn new(ipc: &IpcConfig, name: &str) -> Result<Self, IpcError> {
        quiet_iceoryx_logs();
        let config = iceoryx_config(ipc)?;
        let node_name = NodeName::new(name).map_err(|e| fail("name node", name, e))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|e| fail("create node", name, e))?;
        Ok(Self {
            node,
            producer: producer_id(name),
        })
    }

    /// The underlying iceoryx2 node.
    pub fn node(&self) -> &Node<Svc> {
        &self.node
    }

    /// Removes the resources of every dead node of this system (processes that died without
    /// cleaning up). Returns how many nodes were cleaned and how many could not be.
    pub fn cleanup_dead_nodes(&self) -> (u64, u64) {
        let state = self.node.try_cleanup_dead_nodes();
        (state.cleanups, state.failed_cleanups)
    }

    /// A publisher of `T` on `stream`.
    pub fn publisher<T: Frame>(
        &self,
        stream: &StreamConfig,
    ) -> Result<FramePublisher<T>, IpcError> {
        let service = self.pubsub::<T>(stream)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(|e| fail("create publisher", &stream.service, e))?;
        let notifier = self
            .event(stream)?
            .notifier_builder()
            .create()
            .map_err(|e| fail("create notifier", &stream.service, e))?;
        Ok(FramePublisher {
            publisher,
            notifier,
            seq: 0,
            producer: self.producer,
        })
    }

    /// A subscriber of `T` on `stream`.
    pub fn subscriber<T: Frame>(
        &self,
        stream: &StreamConfig,
    ) -> Result<FrameSubscriber<T>, IpcError> {
        let service = self.pubsub::<T>(stream)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(stream.subscriber_buffer)
            .create()
            .map_err(|e| fail("create subscriber", &stream.service, e))?;
        Ok(FrameSubscriber {
            subscriber,
            service: stream.service.clone(),
            rejected: 0,
        })
    }

    /// A listener for the "new frame" notifications of `stream`.
    pub fn listener(&self, stream: &StreamConfig) -> Result<Listener<Svc>, IpcError> {
        self.event(stream)?
            .listener_builder()
            .create()
            .map_err(|e| fail("create listener", &stream.service, e))
    }

    fn pubsub<T: Frame>(
        &self,
        stream: &StreamConfig,
    ) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, T, ()>, IpcError>
    {
        let name = service_name(&stream.service)?;
        let ours = schema_tag::<T>();
        let key = AttributeKey::new(SCHEMA_KEY.as_bytes())
            .map_err(|e| fail("attribute key", &stream.service, e))?;
        let value = AttributeValue::new(ours.as_bytes())
            .map_err(|e| fail("attribute value", &stream.service, e))?;
        let verifier = AttributeVerifier::new()
            .require(&key, &value)
            .map_err(|e| fail("attribute", &stream.service, e))?;
        self.node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .max_publishers(stream.max_publishers)
            .max_subscribers(stream.max_subscribers)
            .subscriber_max_buffer_size(stream.subscriber_buffer)
            .history_size(stream.history)
            .enable_safe_overflow(true)
            .open_or_create_with_attributes(&verifier)
            .map_err(|e| match e {
                PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                    iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError::IncompatibleTypes
                    | iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError::IncompatibleAttributes,
                ) => {
                    let theirs = match self.schema_of(&name) {
                        // Same tag, other type details: a build whose frame layout differs
                        // without a schema bump.
                        Some(t) if t == ours => format!("{t} with another type layout (a different build)"),
                        Some(t) => t,
                        None => "a different frame type".into(),
                    };
                    IpcError::SchemaMismatch { service: stream.service.clone(), theirs, ours: ours.clone() }
                }
                other => fail("open or create service", &stream.service, other),
            })
    }

    fn event(
        &self,
        stream: &StreamConfig,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<Svc>, IpcError> {
        let name = service_name(&stream.service)?;
        self.node
            .service_builder(&name)
            .event()
            .max_notifiers(stream.max_publishers)
            .max_listeners(stream.max_subscribers + 2)
            .open_or_create()
            .map_err(|e| fail("open or create event service", &stream.service, e))
    }

    /// The schema tag of an existing pub-sub service, read from its attributes.
    fn schema_of(&self, name: &ServiceName) -> Option<String> {
        let details =
            Svc::details(name, self.node.config(), MessagingPattern::PublishSubscribe).ok()??;
        let key = AttributeKey::new(SCHEMA_KEY.as_bytes()).ok()?;
        let tag = details
            .static_details
            .attributes()
            .key_value(&key, 0)?
            .to_string();
        Some(tag)
    }
}

/// `"<type> v<schema>"`.
pub fn schema_tag<T: Frame>() -> String {
    format!("{} v{}", T::NAME, T::SCHEMA)
}

fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(|e| fail("name service", name, e))
}

/// iceoryx2 logs to the console by default; bica keeps it to errors unless `IOX2_LOG_LEVEL`
/// says otherwise.
fn quiet_iceoryx_logs() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| set_log_level_from_env_or(LogLevel::Error));
}

/// Lists the nodes of a system by name: (name, alive). Nodes whose details cannot be read are
/// left out.
pub fn list_nodes(ipc: &IpcConfig) -> Result<Vec<(String, bool)>, IpcError> {
    let config = iceoryx_config(ipc)?;
    let mut out = Vec::new();
    Node::<Svc>::list(&config, |state| {
        let entry = match &state {
            NodeState::Alive(v) => v.details().as_ref().map(|d| (d.name().to_string(), true)),
            NodeState::Dead(v) => v.details().as_ref().map(|d| (d.name().to_string(), false)),
            _ => None,
        };
        out.extend(entry);
        CallbackProgression::Continue
    })
    .map_err(|e| fail("list nodes", &ipc.root, e))?;
    Ok(out)
}

/// Publishes frames of `T`: writes them into loaned shared memory, stamps the header, sends and
/// notifies. Never blocks: a slow subscriber loses its oldest frame, not the publisher's time.
pub struct FramePublisher<T: Frame> {
    publisher: Publisher<Svc, T, ()>,
    notifier: Notifier<Svc>,
    seq: u64,
    producer: u32,
}

impl<T: Frame> FramePublisher<T> {
    /// Loans a frame, zeroes it, lets `fill` write it in place, stamps the header (`seq`,
    /// `captured_ns`, producer, schema, `published_ns` last) and sends it. Returns its `seq`.
    /// The frame is never copied: `fill` writes into the shared memory subscribers read.
    pub fn publish(
        &mut self,
        captured_ns: u64,
        fill: impl FnOnce(&mut T),
    ) -> Result<u64, IpcError> {
        match self.try_publish(captured_ns, |frame| {
            fill(frame);
            Ok::<(), std::convert::Infallible>(())
        })? {
            Ok(seq) => Ok(seq),
        }
    }

    /// As [`Self::publish`], but `fill` may fail: then the loaned frame goes back to iceoryx2
    /// unsent (no subscriber sees it, `seq` does not advance) and `fill`'s error is returned
    /// inside `Ok`. The outer error is iceoryx2's.
    pub fn try_publish<E>(
        &mut self,
        captured_ns: u64,
        fill: impl FnOnce(&mut T) -> Result<(), E>,
    ) -> Result<Result<u64, E>, IpcError> {
        let mut uninit = self
            .publisher
            .loan_uninit()
            .map_err(|e| fail("loan", T::NAME, e))?;
        // SAFETY: `T: Pod`, so the all-zero bit pattern is a valid `T`; the whole payload is
        // zeroed before it is treated as initialised.
        let mut sample = unsafe {
            uninit.payload_mut().as_mut_ptr().write_bytes(0, 1);
            uninit.assume_init()
        };
        let frame = sample.payload_mut();
        if let Err(e) = fill(frame) {
            // dropping the sample returns the loan
            return Ok(Err(e));
        }
        self.seq += 1;
        let header = frame.header_mut();
        header.seq = self.seq;
        header.captured_ns = captured_ns;
        header.producer = self.producer;
        header.schema = T::SCHEMA;
        header.published_ns = now_ns();
        sample.send().map_err(|e| fail("send", T::NAME, e))?;
        self.notifier
            .notify()
            .map_err(|e| fail("notify", T::NAME, e))?;
        Ok(Ok(self.seq))
    }
}

/// A received frame, read in place in shared memory.
pub type FrameSample<T> = Sample<Svc, T, ()>;

/// Receives frames of `T`. A frame whose header carries another schema is dropped unread and
/// counted (here and in the process's [`faults`](crate::faults::faults)), never returned and
/// never an error: one bad frame from another process must not stop a daemon.
pub struct FrameSubscriber<T: Frame> {
    subscriber: Subscriber<Svc, T, ()>,
    service: String,
    rejected: u64,
}

impl<T: Frame> FrameSubscriber<T> {
    /// The next frame of this schema, oldest first, or `None` when there is none. Frames of
    /// another schema on the way are dropped and counted. Never allocates, locks or logs: the
    /// loop thread calls it. An error is a failure of the port itself, not of a frame.
    pub fn receive(&mut self) -> Result<Option<FrameSample<T>>, IpcError> {
        loop {
            let Some(sample) = self
                .subscriber
                .receive()
                .map_err(|e| fail("receive", &self.service, e))?
            else {
                return Ok(None);
            };
            match sample.payload().check_schema() {
                Ok(()) => return Ok(Some(sample)),
                Err(e) => {
                    self.rejected += 1;
                    crate::faults::faults().dropped_frame(&e);
                }
            }
        }
    }

    /// The newest frame, dropping older ones: what a stage that must never fall behind reads.
    pub fn latest(&mut self) -> Result<Option<FrameSample<T>>, IpcError> {
        let mut newest = None;
        while let Some(s) = self.receive()? {
            newest = Some(s);
        }
        Ok(newest)
    }

    /// Frames this subscriber dropped because their header carried another schema.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }
}

#[cfg(test)]
mod root_tests {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    use std::path::PathBuf;

    use super::{IpcError, ensure_private_root};

    fn scratch(name: &str) -> PathBuf {
        use std::os::unix::fs::PermissionsExt;
        tempfile::Builder::new()
            .prefix(&format!("bica-root-{name}-"))
            .permissions(std::fs::Permissions::from_mode(0o755))
            .tempdir()
            .unwrap()
            .keep()
    }

    fn problem(root: &std::path::Path) -> String {
        match ensure_private_root(&format!("{}/", root.display())) {
            Err(IpcError::UnsafeRoot { problem, .. }) => problem,
            other => panic!("{} should be refused, got {other:?}", root.display()),
        }
    }

    #[test]
    fn a_missing_root_is_created_private() {
        let dir = scratch("missing");
        let root = dir.join("a/b");
        ensure_private_root(&format!("{}/", root.display())).unwrap();
        let meta = std::fs::symlink_metadata(&root).unwrap();
        assert_eq!(meta.permissions().mode() & 0o777, 0o700);
        assert_eq!(meta.uid(), crate::paths::effective_uid());
        // and accepted as it is the next time
        ensure_private_root(&root.display().to_string()).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_root_others_can_enter_a_symlink_or_an_open_parent_is_refused() {
        let dir = scratch("refused");
        let open = dir.join("open");
        std::fs::DirBuilder::new()
            .mode(0o750)
            .create(&open)
            .unwrap();
        std::fs::set_permissions(&open, PermissionsExt::from_mode(0o750)).unwrap();
        assert!(problem(&open).contains("mode 0750"), "{}", problem(&open));

        let real = dir.join("real");
        std::fs::DirBuilder::new()
            .mode(0o700)
            .create(&real)
            .unwrap();
        let link = dir.join("link");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        assert!(
            problem(&link).contains("symbolic link"),
            "{}",
            problem(&link)
        );

        let shared = dir.join("shared");
        std::fs::create_dir(&shared).unwrap();
        std::fs::set_permissions(&shared, PermissionsExt::from_mode(0o777)).unwrap();
        let below = shared.join("root");
        assert!(
            problem(&below).contains("writable by other users"),
            "{}",
            problem(&below)
        );
        assert!(!below.exists(), "nothing is created below an open parent");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_root_owned_by_another_user_is_refused() {
        if crate::paths::effective_uid() != 0 {
            return; // only root can give a directory away; CI runs as root
        }
        let dir = scratch("foreign");
        let root = dir.join("root");
        std::fs::DirBuilder::new()
            .mode(0o700)
            .create(&root)
            .unwrap();
        std::os::unix::fs::chown(&root, Some(65534), Some(65534)).unwrap();
        assert!(
            problem(&root).contains("owned by uid 65534"),
            "{}",
            problem(&root)
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
