//! One row of `trials.csv` ([`TrialRecord`]) and the run [`Mode`]: the columns that explain
//! each outcome and replay each trial (SPEC §4).

use std::fmt;

use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::ser::SerializeStruct;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::grasp::candidates::{AcceptedGrasp, SweepResult};
use crate::grasp::sampling::Cylinder;
use crate::outcome::Outcome;
use crate::sim::simulate::DynamicColumns;

/// What a run simulates (SPEC §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Sample, sweep and solve only: the reachability of the seed's fallback sweep.
    Kinematic,
    /// The whole simulated grasp.
    Dynamic,
}

impl Mode {
    /// The name used in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Kinematic => "kinematic",
            Mode::Dynamic => "dynamic",
        }
    }
}

/// One row of `trials.csv` (SPEC §4 column order; extra columns follow the SPEC's). The
/// dynamic columns live in [`DynamicColumns`]; [`COLUMNS`] orders all of them in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRecord {
    /// Trial index.
    pub trial: u64,
    /// Run seed.
    pub seed: u64,
    /// Centroid x, metres.
    pub cyl_x: f64,
    /// Centroid y, metres.
    pub cyl_y: f64,
    /// Centroid z, metres.
    pub cyl_z: f64,
    /// Axis x.
    pub axis_x: f64,
    /// Axis y.
    pub axis_y: f64,
    /// Axis z.
    pub axis_z: f64,
    /// Radius, metres.
    pub radius: f64,
    /// Height, metres.
    pub height: f64,
    /// Mass, kilograms.
    pub mass: f64,
    /// Accepted candidate index 0–16, −1 for none.
    pub candidate: i32,
    /// `primary`, `angle`, `radius` or `none`.
    pub candidate_kind: String,
    /// θ of the accepted candidate, radians.
    pub theta: Option<f64>,
    /// Standoff of the accepted candidate, metres.
    pub standoff: Option<f64>,
    /// Candidates tried (accepted one included).
    pub candidates_tried: u32,
    /// Rejections for IK non-convergence.
    pub reject_ik: u32,
    /// Rejections for converging only outside the joint limits.
    pub reject_limits: u32,
    /// Rejections for table clearance.
    pub reject_table: u32,
    /// Rejections for cylinder clearance.
    pub reject_cylinder: u32,
    /// Rejections for self-collision.
    pub reject_self: u32,
    /// IK iterations of the accepted candidate (pre-grasp + grasp).
    pub ik_iterations: Option<u32>,
    /// Worse position residual of the two accepted solves, metres.
    pub ik_pos_err: Option<f64>,
    /// Worse rotation residual of the two accepted solves, radians.
    pub ik_rot_err: Option<f64>,
    /// The outcome.
    pub outcome: Outcome,
    /// The measured dynamic columns (all `None` unless the trial was simulated).
    pub dynamic: DynamicColumns,
    /// Why a trial was `unstable` (empty otherwise).
    pub unstable_reason: Option<String>,
    /// What the outcome's failure ran into, `reason: subject` first (see
    /// [`crate::run::culprit`]); empty for successes and unstable trials.
    pub culprit: Option<String>,
    /// The step (of `dt`) of the culprit's event in a dynamic trial.
    pub culprit_step: Option<u64>,
    /// The sweep's rejections by culprit: `N reason: subject` entries joined by `; `, in
    /// order of first appearance; empty when no candidate was rejected.
    pub rejected_by: Option<String>,
}

/// The record fields known after the sweep (outcome `no_candidate`, no dynamic columns).
pub fn base_record(seed: u64, trial: u64, cyl: &Cylinder, sw: &SweepResult) -> TrialRecord {
    let (candidate, kind, theta, standoff, iters, pe, re) = match &sw.accepted {
        Some(AcceptedGrasp {
            candidate: c,
            pre,
            grasp,
        }) => (
            c.index as i32,
            c.kind.as_str().to_string(),
            Some(c.theta),
            Some(c.standoff),
            Some((pre.iterations + grasp.iterations) as u32),
            Some(pre.pos_err.max(grasp.pos_err)),
            Some(pre.rot_err.max(grasp.rot_err)),
        ),
        None => (-1, "none".to_string(), None, None, None, None, None),
    };
    TrialRecord {
        trial,
        seed,
        cyl_x: cyl.center.x,
        cyl_y: cyl.center.y,
        cyl_z: cyl.center.z,
        axis_x: cyl.axis.x,
        axis_y: cyl.axis.y,
        axis_z: cyl.axis.z,
        radius: cyl.radius,
        height: cyl.height,
        mass: cyl.mass,
        candidate,
        candidate_kind: kind,
        theta,
        standoff,
        candidates_tried: sw.tried,
        reject_ik: sw.rejections[0],
        reject_limits: sw.rejections[1],
        reject_table: sw.rejections[2],
        reject_cylinder: sw.rejections[3],
        reject_self: sw.rejections[4],
        ik_iterations: iters,
        ik_pos_err: pe,
        ik_rot_err: re,
        outcome: Outcome::NoCandidate,
        dynamic: DynamicColumns::default(),
        unstable_reason: None,
        culprit: None,
        culprit_step: None,
        rejected_by: None,
    }
}

/// Declares the columns of `trials.csv` once, in file order, each with the record field it
/// is (a path into [`TrialRecord`]), and derives from that list the column names, the flat
/// `Serialize` and the `Deserialize` of a row (the `csv` crate cannot flatten nested structs).
macro_rules! columns {
    ($($col:ident => $($field:ident).+),* $(,)?) => {
        /// The columns of `trials.csv`, in file order.
        pub const COLUMNS: &[&str] = &[$(stringify!($col)),*];

        /// A column, numbered in file order.
        #[allow(non_camel_case_types)]
        #[derive(Clone, Copy)]
        enum Column {
            $($col),*
        }

        impl Column {
            fn of(name: &[u8]) -> Option<Column> {
                $(if name == stringify!($col).as_bytes() {
                    return Some(Column::$col);
                })*
                None
            }

            fn read<'de, A: MapAccess<'de>>(
                self,
                rec: &mut TrialRecord,
                map: &mut A,
            ) -> Result<(), A::Error> {
                match self {
                    $(Column::$col => rec.$($field).+ = map.next_value()?,)*
                }
                Ok(())
            }
        }

        impl Serialize for TrialRecord {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                let mut st = s.serialize_struct("TrialRecord", COLUMNS.len())?;
                $(st.serialize_field(stringify!($col), &self.$($field).+)?;)*
                st.end()
            }
        }

        fn read_seq<'de, A: SeqAccess<'de>>(mut seq: A) -> Result<TrialRecord, A::Error> {
            let mut rec = blank();
            let mut i = 0;
            $(
                rec.$($field).+ = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(i, &"a trials.csv row"))?;
                i += 1;
            )*
            let _ = i;
            Ok(rec)
        }
    };
}

columns! {
    trial => trial,
    seed => seed,
    cyl_x => cyl_x,
    cyl_y => cyl_y,
    cyl_z => cyl_z,
    axis_x => axis_x,
    axis_y => axis_y,
    axis_z => axis_z,
    radius => radius,
    height => height,
    mass => mass,
    candidate => candidate,
    candidate_kind => candidate_kind,
    theta => theta,
    standoff => standoff,
    candidates_tried => candidates_tried,
    reject_ik => reject_ik,
    reject_limits => reject_limits,
    reject_table => reject_table,
    reject_cylinder => reject_cylinder,
    reject_self => reject_self,
    ik_iterations => ik_iterations,
    ik_pos_err => ik_pos_err,
    ik_rot_err => ik_rot_err,
    reach_err => dynamic.reach_err,
    cyl_shift_before_close => dynamic.cyl_shift_before_close,
    cyl_tilt_before_close => dynamic.cyl_tilt_before_close,
    contacts_after_close => dynamic.contacts_after_close,
    contacts_after_hold => dynamic.contacts_after_hold,
    lift_dz => dynamic.lift_dz,
    outcome => outcome,
    sim_steps => dynamic.sim_steps,
    reach_rot_err => dynamic.reach_rot_err,
    finger_gap_after_hold => dynamic.finger_gap_after_hold,
    unstable_reason => unstable_reason,
    robust_slip_mm => dynamic.robust_slip_mm,
    robust_held => dynamic.robust_held,
    robust_max_accel => dynamic.robust_max_accel,
    pad1_force => dynamic.pad1_force,
    pad2_force => dynamic.pad2_force,
    pad1_force_min => dynamic.pad1_force_min,
    pad2_force_min => dynamic.pad2_force_min,
    robust_creep_mm => dynamic.robust_creep_mm,
    robust_accel_dev => dynamic.robust_accel_dev,
    robust_not_done => dynamic.robust_not_done,
    culprit => culprit,
    culprit_step => culprit_step,
    rejected_by => rejected_by,
}

// Columns seen while reading a row are tracked in a u64.
const _: () = assert!(COLUMNS.len() <= 64);

/// A record whose every field is overwritten by the reader.
fn blank() -> TrialRecord {
    TrialRecord {
        trial: 0,
        seed: 0,
        cyl_x: 0.0,
        cyl_y: 0.0,
        cyl_z: 0.0,
        axis_x: 0.0,
        axis_y: 0.0,
        axis_z: 0.0,
        radius: 0.0,
        height: 0.0,
        mass: 0.0,
        candidate: -1,
        candidate_kind: String::new(),
        theta: None,
        standoff: None,
        candidates_tried: 0,
        reject_ik: 0,
        reject_limits: 0,
        reject_table: 0,
        reject_cylinder: 0,
        reject_self: 0,
        ik_iterations: None,
        ik_pos_err: None,
        ik_rot_err: None,
        outcome: Outcome::NoCandidate,
        dynamic: DynamicColumns::default(),
        unstable_reason: None,
        culprit: None,
        culprit_step: None,
        rejected_by: None,
    }
}

/// A column name read as a map key (`None`: not a column; ignored like serde's derive does).
struct ColumnKey(Option<Column>);

impl<'de> Deserialize<'de> for ColumnKey {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct KeyVisitor;
        impl Visitor<'_> for KeyVisitor {
            type Value = ColumnKey;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a trials.csv column name")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<ColumnKey, E> {
                Ok(ColumnKey(Column::of(v.as_bytes())))
            }
            fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<ColumnKey, E> {
                Ok(ColumnKey(Column::of(v)))
            }
        }
        d.deserialize_identifier(KeyVisitor)
    }
}

struct RecordVisitor;

impl<'de> Visitor<'de> for RecordVisitor {
    type Value = TrialRecord;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a trials.csv row")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<TrialRecord, A::Error> {
        read_seq(seq)
    }

    /// Every column must be present exactly once; unknown columns are skipped.
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<TrialRecord, A::Error> {
        let mut rec = blank();
        let mut seen = 0u64;
        while let Some(ColumnKey(col)) = map.next_key()? {
            let Some(col) = col else {
                map.next_value::<de::IgnoredAny>()?;
                continue;
            };
            let bit = 1u64 << col as u32;
            if seen & bit != 0 {
                return Err(de::Error::duplicate_field(COLUMNS[col as usize]));
            }
            seen |= bit;
            col.read(&mut rec, &mut map)?;
        }
        match (0..COLUMNS.len()).find(|&i| seen & (1u64 << i) == 0) {
            Some(i) => Err(de::Error::missing_field(COLUMNS[i])),
            None => Ok(rec),
        }
    }
}

impl<'de> Deserialize<'de> for TrialRecord {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_struct("TrialRecord", COLUMNS, RecordVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The header of `trials.csv`: the columns before the dynamic ones moved into
    /// [`DynamicColumns`], in the same order, then the robustness and the culprit columns.
    const HEADER: &str = "trial,seed,cyl_x,cyl_y,cyl_z,axis_x,axis_y,axis_z,radius,height,mass,candidate,candidate_kind,theta,standoff,candidates_tried,reject_ik,reject_limits,reject_table,reject_cylinder,reject_self,ik_iterations,ik_pos_err,ik_rot_err,reach_err,cyl_shift_before_close,cyl_tilt_before_close,contacts_after_close,contacts_after_hold,lift_dz,outcome,sim_steps,reach_rot_err,finger_gap_after_hold,unstable_reason,robust_slip_mm,robust_held,robust_max_accel,pad1_force,pad2_force,pad1_force_min,pad2_force_min,robust_creep_mm,robust_accel_dev,robust_not_done,culprit,culprit_step,rejected_by\n";

    fn simulated() -> TrialRecord {
        let mut r = blank();
        r.trial = 7;
        r.seed = 3;
        r.cyl_x = 0.1 + 0.2;
        r.axis_z = -1.0 / 3.0;
        r.candidate = 16;
        r.candidate_kind = "radius".into();
        r.theta = Some(std::f64::consts::PI);
        r.ik_iterations = Some(12);
        r.outcome = Outcome::Unstable;
        r.dynamic = DynamicColumns {
            reach_err: Some(1e-300),
            reach_rot_err: Some(0.25),
            cyl_shift_before_close: Some(f64::MIN_POSITIVE),
            cyl_tilt_before_close: Some(89.999_999_999_9),
            contacts_after_close: Some(2),
            contacts_after_hold: Some(0),
            lift_dz: Some(-0.0),
            finger_gap_after_hold: Some(0.046_000_000_000_000_1),
            sim_steps: Some(1234),
            robust_slip_mm: Some(0.25),
            robust_held: Some(false),
            robust_max_accel: Some(10.0),
            pad1_force: Some(19.75),
            pad2_force: Some(20.5),
            pad1_force_min: Some(0.0),
            pad2_force_min: Some(1e-3),
            robust_creep_mm: Some(0.01),
            robust_accel_dev: Some(0.03),
            robust_not_done: Some(2),
        };
        r.unstable_reason = Some("step 3 (close): cylinder: speed 21.000 m/s > 20, \"x\"".into());
        r.culprit = Some("self: panda_link0\u{2013}panda_hand".into());
        r.culprit_step = Some(417);
        r.rejected_by = Some("2 self: panda_link0\u{2013}panda_hand; 1 ik: residual".into());
        r
    }

    fn write(rows: &[TrialRecord]) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        for r in rows {
            w.serialize(r).unwrap();
        }
        String::from_utf8(w.into_inner().unwrap()).unwrap()
    }

    #[test]
    fn the_header_is_the_flat_column_list() {
        let text = write(&[blank()]);
        assert_eq!(text.lines().next().unwrap().to_string() + "\n", HEADER);
        assert_eq!(COLUMNS.join(",") + "\n", HEADER);
    }

    #[test]
    fn rows_round_trip_bit_exactly() {
        let rows = vec![simulated(), blank()];
        let text = write(&rows);
        let back: Vec<TrialRecord> = csv::Reader::from_reader(text.as_bytes())
            .deserialize()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(back, rows);
        assert_eq!(
            back[0].dynamic.lift_dz.unwrap().to_bits(),
            (-0.0f64).to_bits()
        );
        assert_eq!(write(&back), text);
    }

    #[test]
    fn a_missing_or_repeated_column_is_an_error() {
        let text = write(&[simulated()]);
        let read = |t: String| {
            csv::Reader::from_reader(t.as_bytes())
                .deserialize::<TrialRecord>()
                .next()
                .unwrap()
                .unwrap_err()
                .to_string()
        };
        let missing = read(text.replacen(",lift_dz,", ",lift_dzz,", 1));
        assert!(missing.contains("missing field `lift_dz`"), "{missing}");
        let twice = read(text.replacen(",sim_steps,", ",lift_dz,", 1));
        assert!(twice.contains("duplicate field `lift_dz`"), "{twice}");
    }
}
