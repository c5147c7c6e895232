//! The teleop pipeline end to end without the network: Vuer CONTROLLER_MOVE messages as the
//! official client packs them → decode → mapping → IK → the MuJoCo twin through the `Robot`
//! interface; the simulated hand follows the controller, and the deadman stops the chassis.

use std::time::{Duration, Instant};

use asa_robot::kinematics::Monte02;
use asa_robot::robot::Robot;
use asa_server::teleop::command::CommandBuilder;
use asa_server::teleop::mapping::{Teleop, TeleopParams};
use asa_server::vuer::decode::decode;
use asa_sim::sim_robot::{SimRobot, SimRobotOptions};
use rmpv::Value;

fn controller_move(right: [f64; 3], squeeze: f64, stick_y: f64) -> Vec<u8> {
    let pose = |p: [f64; 3]| {
        let m = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, p[0], p[1], p[2], 1.0];
        Value::Array(m.iter().map(|&v| Value::F64(v)).collect())
    };
    let state = |squeeze: f64, stick_y: f64| {
        Value::Map(vec![
            (Value::from("squeezeValue"), Value::F64(squeeze)),
            (Value::from("squeeze"), Value::Boolean(squeeze > 0.5)),
            (Value::from("thumbstickValue"), Value::Array(vec![Value::F64(0.0), Value::F64(stick_y)])),
        ])
    };
    let msg = Value::Map(vec![
        (Value::from("etype"), Value::from("CONTROLLER_MOVE")),
        (Value::from("ts"), Value::F64(1.7e9)),
        (
            Value::from("value"),
            Value::Map(vec![
                (Value::from("right"), pose(right)),
                (Value::from("rightState"), state(squeeze, 0.0)),
                (Value::from("left"), pose([-0.2, 1.0, -0.3])),
                (Value::from("leftState"), state(0.0, stick_y)),
            ]),
        ),
    ]);
    let mut out = Vec::new();
    rmpv::encode::write_value(&mut out, &msg).expect("pack");
    out
}

#[test]
fn the_simulated_hand_follows_the_operators_controller_and_the_deadman_stops_the_base() {
    let mut robot = SimRobot::new(SimRobotOptions { camera_fps: 0.0, ..Default::default() }).expect("robot");
    robot.connect().expect("connect");
    let mut teleop = Teleop::new(TeleopParams::default());
    let mut commands = CommandBuilder::new(Monte02::load().expect("model"));
    let start = Instant::now();
    let now = || start.elapsed().as_secs_f64();

    let q0 = robot.get_observation().expect("obs").joint_positions;
    let ee0 = commands.end_effectors(&q0)[1].translation.vector;

    // Squeeze, then move the controller 8 cm forward (WebXR −z) over a second at 30 Hz while
    // pulling the left stick back (the table is in front); then hold still for a second.
    for i in 0..=60 {
        let s = (i.min(30) as f64) / 30.0;
        let bytes = controller_move([0.2, 1.0, -0.3 - 0.08 * s], 1.0, 1.0);
        let event = decode(&bytes).expect("decodes").event;
        let obs = robot.get_observation().expect("obs");
        let ee = commands.end_effectors(&obs.joint_positions);
        teleop.on_event(&event, now(), ee);
        let action = commands.build(&teleop.targets(now()), &obs.joint_positions);
        robot.send_action(&action).expect("send");
        std::thread::sleep(Duration::from_millis(33));
    }
    let obs = robot.get_observation().expect("obs");
    // The command moves the hand exactly as the controller moved; the position servos follow
    // it within their tracking error under gravity (a few cm on this arm).
    let sent = commands.build(&teleop.targets(now()), &obs.joint_positions);
    let commanded = commands.end_effectors(&sent.joint_targets)[1].translation.vector - ee0;
    assert!(
        (commanded.x - 0.08).abs() < 0.005 && commanded.y.abs() < 0.005 && commanded.z.abs() < 0.005,
        "commanded {commanded:?}"
    );
    let moved = commands.end_effectors(&obs.joint_positions)[1].translation.vector - ee0;
    assert!(moved.x > 0.04 && moved.y.abs() < 0.02 && moved.z.abs() < 0.03, "hand moved {moved:?}");
    assert!(obs.chassis.v < -0.1, "the stick drives the base backwards: v = {}", obs.chassis.v);

    // The operator's input stops arriving: after the deadman timeout the base stops.
    std::thread::sleep(Duration::from_millis(300));
    let obs = robot.get_observation().expect("obs");
    let action = commands.build(&teleop.targets(now()), &obs.joint_positions);
    assert_eq!(action.chassis.v, 0.0);
    robot.send_action(&action).expect("send");
    std::thread::sleep(Duration::from_millis(500));
    assert!(robot.get_observation().expect("obs").chassis.v.abs() < 0.02, "base stopped");
    robot.disconnect().expect("disconnect");
}
