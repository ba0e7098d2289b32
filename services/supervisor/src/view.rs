//! The live view of `aviary run --view [ADDR]` and `aviary replay --view [ADDR]`:
//! where it listens (ADDR is `PORT`, `HOST:PORT` or `[V6]:PORT`; the default is
//! `127.0.0.1:8765`, Foxglove's default port), whether that port is free, and how the
//! `aviary-view` process is started.

use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener};
use std::path::Path;

use aviary_interfaces::roles::Role;
use aviary_interfaces::topics::RunName;

use crate::group::{role_launch, Launch, SpawnError};

/// Foxglove's default WebSocket port.
pub const DEFAULT_PORT: u16 = 8765;

/// The default listening address: loopback only, so a run is not exposed to the
/// network unless the user names another interface.
pub const DEFAULT_ADDR: SocketAddr = SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), DEFAULT_PORT);

/// A `--view` value that is not an address.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "--view `{0}`: expected PORT (0..=65535), HOST:PORT with an IP address, or [IPv6]:PORT \
     (e.g. 8765, 127.0.0.1:8765, [::1]:8765)"
)]
pub struct AddrError(pub String);

/// Parses a `--view` value; an empty value means [`DEFAULT_ADDR`]. Port 0 asks the
/// system for a free port (the view prints the one it got).
pub fn parse_view_addr(text: &str) -> Result<SocketAddr, AddrError> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(DEFAULT_ADDR);
    }
    if let Ok(port) = t.parse::<u16>() {
        return Ok(SocketAddr::new(DEFAULT_ADDR.ip(), port));
    }
    if let Some(host) = t.strip_prefix("localhost:") {
        let port = host
            .parse::<u16>()
            .map_err(|_| AddrError(text.to_string()))?;
        return Ok(SocketAddr::new(DEFAULT_ADDR.ip(), port));
    }
    t.parse::<SocketAddr>()
        .map_err(|_| AddrError(text.to_string()))
}

/// The port of `addr` cannot be listened on.
#[derive(Debug, thiserror::Error)]
#[error(
    "--view {addr}: cannot listen on port {port}: {source} (is another `--view` running? \
     choose another port with --view HOST:PORT)"
)]
pub struct PortBusy {
    pub addr: SocketAddr,
    pub port: u16,
    #[source]
    pub source: std::io::Error,
}

/// Checks that `addr` can be listened on, before the group starts (the view itself
/// binds it a moment later; port 0 is always free).
pub fn check_port(addr: SocketAddr) -> Result<(), PortBusy> {
    if addr.port() == 0 {
        return Ok(());
    }
    TcpListener::bind(addr)
        .map(drop)
        .map_err(|source| PortBusy {
            addr,
            port: addr.port(),
            source,
        })
}

/// How to start the view of run `run`: `aviary-view --run NAME --scenario PATH --addr
/// IP:PORT [--follow-clock]`. It follows the clock (wakes on every frame) when the
/// frames are paced to the wall clock; in an unpaced lockstep it wakes at a display
/// rate and skips what it cannot forward.
pub fn view_launch(
    run: &RunName,
    scenario: &Path,
    addr: SocketAddr,
    follow_clock: bool,
) -> Result<Launch, SpawnError> {
    let mut launch = role_launch(Role::View, run, scenario, Path::new(""), false)?;
    launch.args.push("--addr".into());
    launch.args.push(addr.to_string());
    if follow_clock {
        launch.args.push("--follow-clock".into());
    }
    Ok(launch)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ports_hosts_and_defaults() {
        assert_eq!(parse_view_addr("").unwrap(), DEFAULT_ADDR);
        assert_eq!(
            parse_view_addr("9000").unwrap(),
            "127.0.0.1:9000".parse().unwrap()
        );
        assert_eq!(
            parse_view_addr("localhost:0").unwrap(),
            "127.0.0.1:0".parse().unwrap()
        );
        assert_eq!(
            parse_view_addr("0.0.0.0:8765").unwrap(),
            "0.0.0.0:8765".parse().unwrap()
        );
        assert_eq!(
            parse_view_addr("[::1]:8766").unwrap(),
            "[::1]:8766".parse().unwrap()
        );
    }

    #[test]
    fn bad_values_are_refused_with_the_forms_that_work() {
        for bad in ["65536", "-1", "host:80", "1.2.3.4", "1.2.3.4:99999", "nan"] {
            let e = parse_view_addr(bad).expect_err(bad);
            assert!(e.to_string().contains(bad), "{e}");
            assert!(e.to_string().contains("HOST:PORT"), "{e}");
        }
    }

    #[test]
    fn a_busy_port_is_named() {
        let held = TcpListener::bind("127.0.0.1:0").expect("a free port");
        let addr = held.local_addr().expect("its address");
        let e = check_port(addr).expect_err("the port is held");
        assert!(
            e.to_string().contains(&format!("port {}", addr.port())),
            "{e}"
        );
        drop(held);
        check_port(addr).expect("free again");
        check_port("127.0.0.1:0".parse().unwrap()).expect("port 0 is always free");
    }
}
