//! Probe: how far does an untouched upright cylinder creep on the table? (arm parked at home)
use grasp_harness::grasp::sampling::Cylinder;
use grasp_harness::sim::motion::MotionPlan;
use grasp_harness::sim::simulate::simulate;
use grasp_harness::{robot::model::RobotModel, scene};
fn main() {
    let sets: Vec<String> = std::env::args().skip(1).collect();
    let s = scene::load(std::path::Path::new("scenes/default.toml"), &sets).unwrap();
    let robot = RobotModel::load(&s.robot_files(), &s.scene.robot, &s.scene.gripper).unwrap();
    let arm = grasp_harness::sim::arm::PreparedArm::new(&robot).unwrap();
    let home = robot.home.clone();
    let plan = MotionPlan {
        home: home.clone(),
        gripper_open: 0.04,
        gripper_closed: 0.0,
        pregrasp: home.clone(),
        approach: vec![home.clone(), home.clone()],
        lift: vec![home.clone(), home.clone()],
        pregrasp_tcp: robot.tcp_pose(&home),
        robust: Default::default(),
    };
    for (x, y, r, h, m) in [
        (0.5, 0.0, 0.03, 0.12, 0.3),
        (0.35, 0.33, 0.023, 0.113, 0.354),
        (0.45, -0.3, 0.02, 0.18, 0.1),
    ] {
        let spec = Cylinder {
            center: nalgebra::Point3::new(x, y, h / 2.0),
            axis: nalgebra::Vector3::z_axis(),
            radius: r,
            height: h,
            mass: m,
            held: false,
        };
        let res = simulate(
            &arm,
            &spec,
            &s.sim_config(),
            &plan,
            None,
            grasp_harness::stop::Stop::NEVER,
        )
        .expect("never stopped");
        println!(
            "cyl at ({x},{y}) r {r}: shift after 2.5 s {:.3} mm tilt {:.3} deg outcome {:?}",
            res.columns.cyl_shift_before_close.unwrap_or(f64::NAN) * 1000.0,
            res.columns.cyl_tilt_before_close.unwrap_or(f64::NAN),
            res.outcome
        );
    }
}
