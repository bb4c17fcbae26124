//! How a gripper's pad-to-pad width changes with its drive value, |dw/dθ|: the linkage
//! ratio that turns a pad force into the drive's effort by virtual work (`sim::grip`), from
//! the model's forward kinematics alone.

use crate::robot::model::RobotModel;

/// Samples of the drive's range in the width table of a linkage gripper.
const WIDTH_SAMPLES: usize = 65;

/// How the pad-to-pad width w changes with the drive value θ, |dw/dθ| (m/m or m/rad).
#[derive(Clone, Debug, PartialEq)]
pub enum WidthSlope {
    /// Pads on prismatic joints moving them apart along one line: a constant slope.
    Constant(f64),
    /// A linkage: |dw/dθ| sampled at equally spaced drive values from `start` by `step`
    /// (central differences of the model's pad-to-pad distance, arm at home).
    Table {
        /// The first drive value.
        start: f64,
        /// The spacing of the samples (signed: from open towards closed).
        step: f64,
        /// |dw/dθ| at each sample.
        slope: Vec<f64>,
    },
}

impl WidthSlope {
    /// The slope of `model`'s gripper with every follower moving with the drive
    /// (`drive_alone` false) or with the drive moving alone: `Constant` for prismatic pads
    /// along one line (`linear`: the multipliers' sum, or the drive's own 1), else sampled
    /// from open to closed.
    pub fn of(model: &RobotModel, linear: bool, drive_alone: bool) -> Self {
        let g = &model.gripper;
        if linear {
            return WidthSlope::Constant(match drive_alone {
                true => 1.0,
                false => g.joints.iter().map(|j| j.mimic.multiplier.abs()).sum(),
            });
        }
        let n = WIDTH_SAMPLES;
        let step = (g.closed - g.open) / (n - 1) as f64;
        let h = 0.5 * step;
        let width = |at: f64, shift: f64| match drive_alone {
            true => model.pad_distance_drive_shifted(&model.home, at, shift),
            false => model.pad_distance(&model.home, at + shift),
        };
        let slope = (0..n)
            .map(|i| {
                let at = g.open + step * i as f64;
                ((width(at, h) - width(at, -h)) / step).abs()
            })
            .collect();
        WidthSlope::Table {
            start: g.open,
            step,
            slope,
        }
    }

    /// |dw/dθ| at drive value `g` (linear between samples, the end values beyond them).
    pub fn at(&self, g: f64) -> f64 {
        match self {
            WidthSlope::Constant(s) => *s,
            WidthSlope::Table { start, step, slope } => {
                let x = ((g - start) / step).clamp(0.0, (slope.len() - 1) as f64);
                let k = (x.floor() as usize).min(slope.len() - 2);
                let f = x - k as f64;
                slope[k] + f * (slope[k + 1] - slope[k])
            }
        }
    }
}
