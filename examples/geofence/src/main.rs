//! `aviary-geofence`: an example custom process built on the interfaces crate. It
//! subscribes to every vehicle's state and publishes a `GEOFENCE` event on the
//! vehicle's event topic when it leaves the box (and when it comes back).
//!
//! Launched by the supervisor from a scenario's `[[process]]` table (with
//! `publish = ["v0/events"]`, and `lockstep = true` to see every state), or by hand
//! against a live run: `aviary-geofence --run NAME --min -5 -5 0 --max 5 5 4` (then
//! read-only: without a grant its event publisher is refused, so it prints instead).

use std::time::Duration;

use anyhow::{Context, Result};
use aviary_geofence::{Fence, Monitor, Transition};
use aviary_interfaces::bus::{Attached, BusError, Publisher};
use aviary_interfaces::msgs::{event_kind, Event, Header};
use clap::Parser;

#[derive(Parser)]
#[command(name = "aviary-geofence", about = "Reports vehicles leaving a box")]
struct Args {
    /// Run to attach to (default: AVIARY_RUN, set by the supervisor).
    #[arg(long)]
    run: Option<String>,
    /// Process name when started by hand.
    #[arg(long, default_value = "geofence")]
    name: String,
    /// Lower corner of the box [m] (x y z, world ENU).
    #[arg(long, num_args = 3, allow_negative_numbers = true, required = true)]
    min: Vec<f64>,
    /// Upper corner of the box [m].
    #[arg(long, num_args = 3, allow_negative_numbers = true, required = true)]
    max: Vec<f64>,
}

fn corner(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

fn main() {
    if let Err(e) = run() {
        eprintln!("aviary-geofence: error: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let args = Args::parse();
    let fence = Fence::new(corner(&args.min), corner(&args.max)).context("--min/--max")?;
    let mut att = Attached::from_env(args.run.as_deref(), &args.name)?;
    let n = att.topics.vehicles();
    let clock = att.bus.subscriber(&att.topics.clock())?;
    let states = (0..n)
        .map(|v| att.bus.subscriber(&att.topics.state(v)))
        .collect::<Result<Vec<_>, _>>()?;
    // Events need a grant; without one we are read-only and print instead.
    let mut events: Vec<Option<Publisher<Event>>> = Vec::new();
    for v in 0..n {
        match att.bus.publisher(&att.topics.vehicle_events(v)) {
            Ok(p) => events.push(Some(p)),
            Err(e @ BusError::PublisherSlotTaken { .. }) => {
                eprintln!("aviary-geofence: read-only for vehicle {v}: {e}");
                events.push(None);
            }
            Err(e) => return Err(e.into()),
        }
    }
    let source = att.name.clone();
    let mut monitor = Monitor::new(fence, n as usize);
    let mut received = 0u64;
    eprintln!(
        "aviary-geofence: `{}` watching {n} vehicle(s) in run `{}` (box {:?} – {:?}{})",
        att.name,
        att.run,
        fence.min,
        fence.max,
        if att.lockstep { ", lockstep" } else { "" }
    );
    let listeners = states.iter().map(|s| s.listener()).collect();
    att.serve(&clock, listeners, Duration::from_secs(10), || -> Result<()> {
        for (v, sub) in states.iter().enumerate() {
            let mut result = Ok(());
            sub.drain(|s| {
                received += 1;
                let Some(t) = monitor.update(v, s.position) else {
                    return;
                };
                let (code, value, text) = match t {
                    Transition::Left { distance } => (
                        1,
                        distance,
                        format!(
                            "vehicle {v} left the geofence at t = {:.2} s ({distance:.2} m outside)",
                            s.header.stamp_ns as f64 * 1e-9
                        ),
                    ),
                    Transition::Reentered => (
                        0,
                        0.0,
                        format!(
                            "vehicle {v} is back inside the geofence at t = {:.2} s",
                            s.header.stamp_ns as f64 * 1e-9
                        ),
                    ),
                };
                let ev = Event::new(
                    Header::new(v as u32, s.header.frame, s.header.stamp_ns, 0),
                    event_kind::GEOFENCE,
                    code,
                    value,
                    &source,
                    &text,
                );
                match &mut events[v] {
                    Some(p) => result = p.publish(ev).map_err(anyhow::Error::from),
                    None => println!("{text}"),
                }
            })?;
            result?;
        }
        Ok(())
    })?;
    eprintln!("aviary-geofence: done, {received} states checked");
    Ok(())
}
