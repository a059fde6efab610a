//! `tandem watch`: one episode step by step, the grid, the robot's belief, actions and
//! events, drawn in place on a terminal or as frames one after another.

use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::Result;
use tandem_io::Model;
use tandem_sim::{DomainWorld, GenerativeWorld, ModelWorld, run_episode};

use super::{horizon, human_for, robot};
use crate::cli::WatchArgs;
use crate::render;

pub fn watch(args: WatchArgs) -> Result<ExitCode> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let (model, policy, _) = robot(
        &args.model,
        args.policy.as_deref(),
        args.baseline,
        &interrupt,
    )?;
    let human = human_for(&model, args.human)?;
    let horizon = horizon(args.horizon, &model)?;
    let (_, trace) = match (&model, human) {
        (Model::Generative { planner, .. }, Some(h)) => {
            let mut world = GenerativeWorld::of_kind(planner.generative(), h);
            run_episode(&mut world, &*policy, args.seed, 0, horizon, true)?
        }
        (Model::Scenario { domain, momdp, .. }, Some(h)) => {
            let mut world = DomainWorld::of_kind(domain, momdp, h);
            run_episode(&mut world, &*policy, args.seed, 0, horizon, true)?
        }
        _ => {
            let mut world = ModelWorld::new(model.momdp()?);
            run_episode(&mut world, &*policy, args.seed, 0, horizon, true)?
        }
    };
    let trace = trace.expect("traced");
    let domain = model.semantics();
    let plain = args.frames || !render::stdout_draws_in_place();
    let mut out = std::io::stdout().lock();
    for t in 0..=trace.steps.len() {
        let frame = render::frame(domain, &trace, t, horizon);
        if plain {
            if t > 0 {
                writeln!(out)?;
            }
            write!(out, "{frame}")?;
        } else {
            // Clear the screen and draw in place.
            write!(out, "\x1b[2J\x1b[H{frame}")?;
            out.flush()?;
            if t < trace.steps.len() {
                std::thread::sleep(Duration::from_millis(args.delay));
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
