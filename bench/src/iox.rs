//! Bare iceoryx2 helpers shared by the bare transports: a namespace's own config,
//! nodes, event services, and error conversion.

use std::fmt::Debug;

use anyhow::{anyhow, Result};
use aviary_interfaces::topics::RunName;
use iceoryx2::config::Config;
use iceoryx2::prelude::*;

/// The iceoryx2 service flavour (inter-process).
pub type Svc = ipc::Service;

/// Converts an iceoryx2 error (they are `Debug`) into an error naming the call.
pub fn io<T, E: Debug>(what: &str, r: Result<T, E>) -> Result<T> {
    r.map_err(|e| anyhow!("bare iceoryx2: {what}: {e:?}"))
}

/// The iceoryx2 config of a namespace: its own prefix and root path.
pub fn config(run: &RunName) -> Result<Config> {
    let mut cfg = Config::default();
    cfg.global.prefix = io("prefix", FileName::new(run.shm_prefix().as_bytes()))?;
    let root = io("root path", Path::new(run.root_path().as_bytes()))?;
    cfg.global.set_root_path(&root);
    Ok(cfg)
}

/// This process's node `name` in namespace `run`.
pub fn node(run: &RunName, name: &str) -> Result<Node<Svc>> {
    set_log_level_from_env_or(LogLevel::Error);
    let name = io("node name", NodeName::new(name))?;
    io(
        "create node",
        NodeBuilder::new()
            .name(&name)
            .config(&config(run)?)
            .create::<Svc>(),
    )
}

/// The event service `name` (default QoS).
pub fn event(
    node: &Node<Svc>,
    name: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<Svc>> {
    io(
        "open event service",
        node.service_builder(&service_name(name)?)
            .event()
            .open_or_create(),
    )
}

/// A service name.
pub fn service_name(name: &str) -> Result<ServiceName> {
    io("service name", ServiceName::new(name))
}
