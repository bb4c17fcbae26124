//! `robot`: the scene's robot loaded as a run loads it, and its report.

use std::process::ExitCode;

use crate::cli::{default_scene, RobotArgs};
use crate::console::{say, warn_line};
use crate::error::{HarnessError, Result};
use crate::grasp::preview::Preview;
use crate::robot::facts::RobotFacts;
use crate::robot::grasp_frame::TcpNeeds;
use crate::robot::inspect::{inspect, RobotReport};
use crate::robot::model::RobotModel;
use crate::robot::tcp_check::tcp_report;
use crate::scene;
use crate::sim::arm::PreparedArm;

/// `robot` as a command: the report on stdout, each warning a `warning:` line and each
/// problem a `problem:` line on stderr; exit 2 when there are problems.
pub fn robot_command(a: &RobotArgs) -> Result<ExitCode> {
    let rep = robot(a)?;
    say(&rep.text);
    for w in &rep.facts.warnings {
        warn_line(&format!("warning: {w}"));
    }
    for p in &rep.facts.problems {
        warn_line(&format!("problem: {p}"));
    }
    Ok(match rep.facts.problems.len() {
        0 => ExitCode::SUCCESS,
        _ => ExitCode::from(2),
    })
}

/// `robot`: loads the scene's robot exactly as a run does (the same errors, exit 2) and
/// inspects it. The two loader checks a user comes here to diagnose are problems in the
/// report instead of errors: a home outside the joint limits (the loader's message, the
/// only problem then) and a largest cylinder wider than the opening.
pub fn robot(a: &RobotArgs) -> Result<RobotReport> {
    let loaded = scene::load(&a.scene.clone().unwrap_or_else(default_scene), &a.set)?;
    let s = &loaded.scene;
    let mut model = match RobotModel::load(&loaded.robot_files(), &s.robot, &s.gripper) {
        Ok(m) => m,
        Err(e @ HarnessError::HomeOutsideLimits { .. }) => {
            return Ok(RobotReport {
                text: String::new(),
                facts: RobotFacts {
                    problems: vec![e.to_string()],
                    ..RobotFacts::default()
                },
            })
        }
        Err(e) => return Err(e),
    };
    model.skip_touching_gripper_pairs(s.acceptance.margin);
    // The physics arm's own checks, as a (default, dynamic) run makes them.
    PreparedArm::new(&model)?;
    let mut report = inspect(&model, s.acceptance.margin);
    let needs = TcpNeeds {
        radius_max: s.cylinder.radius.max,
        half_height: s.cylinder.height.max / 2.0,
        margin: s.acceptance.margin,
    };
    let (text, problems) = tcp_report(&model, needs);
    report.text.push('\n');
    report.text.push_str(&text);
    report.facts.problems.extend(problems);
    if let Err(m) = scene::check_opening(s, model.gripper.opening) {
        report.facts.problems.push(m);
    }
    if let Some(n) = a.preview {
        // The trials need the robot a run loads: with problems a preview may not load.
        match Preview::run(&loaded, n, a.seed) {
            Ok(p) => {
                report.text.push('\n');
                report.text.push_str(&p.text(&model));
                report.facts.warnings.extend(p.warnings(
                    &model,
                    s.acceptance.margin,
                    s.cylinder.height.max,
                ));
            }
            Err(e) => report.text.push_str(&format!("\npreview: not run ({e})\n")),
        }
    }
    Ok(report)
}
