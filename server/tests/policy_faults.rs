//! Policy faults closed-loop in the lockstep twin, over a real socket: a policy server that
//! answers a text error, wrong shapes, NaN, a chunk shorter than the actions to execute, too
//! slowly (a late chunk), or dies. Each time the
//! robot holds at once — the arms at their last command, the chassis stopped — nothing the
//! faulty reply carried is executed, autonomy stays stopped until resumed, and every command
//! the twin received is inside the limits.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use asa_deploy::deployment::{DeployOptions, Deployment};
use asa_policy::deploy::RemotePolicy;
use asa_policy::{ClientOptions, Field, Handler, Message, NdArray, PolicyServer};
use asa_robot::kinematics::Monte02;
use asa_robot::limits::Limits;
use asa_robot::robot::{Action, ChassisTwist, Robot};
use asa_robot::tasks::TaskCatalog;
use asa_sim::lockstep::{LockstepOptions, LockstepSim};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Fine,
    TextError,
    WrongShape,
    NaN,
    Short,
    Slow,
}

/// Plans "stay where you are" (the observed state, 12 times: a chunk length of its own, not
/// the paper's 30) until told to misbehave. It refuses an observation whose history is not the
/// full fixed shape, from the first request on.
struct Faulty(Arc<Mutex<Mode>>);

impl Handler for Faulty {
    fn metadata(&self) -> Message {
        Message::new()
    }
    fn infer(&mut self, obs: &Message) -> Result<Message, String> {
        let state = match obs.get("observation/state") {
            Some(Field::Array(a)) => a.to_f32().map_err(|e| e.to_string())?,
            _ => return Err("no state".into()),
        };
        let shape = |k: &str| match obs.get(k) {
            Some(Field::Array(a)) => Ok(a.shape.clone()),
            _ => Err(format!("no {k}")),
        };
        if shape("observation/history_images")? != [5, 224, 224, 3] || shape("observation/state_history")? != [5, 29] {
            return Err(format!("a history of shape {:?}", shape("observation/history_images")?));
        }
        if !matches!(obs.get("observation/history_count"), Some(Field::Int(0..=5))) {
            return Err("no history count".into());
        }
        let mode = *self.0.lock().map_err(|e| e.to_string())?;
        let (rows, dim, value) = match mode {
            Mode::WrongShape => (12, 28, None),
            Mode::NaN => (12, 29, Some(f32::NAN)),
            Mode::Short => (8, 29, None),
            _ => (12, 29, None),
        };
        match mode {
            Mode::TextError => return Err("Traceback: the model crashed".into()),
            Mode::Slow => std::thread::sleep(Duration::from_millis(600)),
            _ => {}
        }
        let mut flat = Vec::new();
        for _ in 0..rows {
            let mut s = state[..dim.min(state.len())].to_vec();
            if let Some(v) = value {
                s[3] = v;
            }
            flat.extend(s);
        }
        let mut m = Message::new();
        m.insert("actions", NdArray::from_f32(vec![rows, dim], &flat));
        m.insert("cognitive", 0.0);
        Ok(m)
    }
}

struct Served {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Served {
    fn start(addr: &str, mode: Arc<Mutex<Mode>>) -> (Self, String) {
        let server = PolicyServer::bind(addr).expect("bind");
        let url = format!("ws://{}", server.local_addr());
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let thread = std::thread::spawn(move || {
            let _ = server.serve(move || Faulty(mode.clone()), s);
        });
        (Self { stop, thread: Some(thread) }, url)
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[test]
fn every_policy_fault_holds_the_robot_and_nothing_stale_or_unlimited_is_sent() {
    let catalog = TaskCatalog::builtin().expect("catalog");
    let task = catalog.task("croissant_search").expect("task");
    let kin = Monte02::load().expect("model");
    let limits = Limits::monte02().expect("limits");
    let mut twin = LockstepSim::new(task, LockstepOptions { camera_fps: 3.0, ..Default::default() }).expect("twin");
    let mode = Arc::new(Mutex::new(Mode::Fine));
    let (mut served, url) = Served::start("127.0.0.1:0", mode.clone());
    let opts = ClientOptions { reply_timeout: Duration::from_millis(300), ..Default::default() };
    let mut policy = RemotePolicy::new(&url, opts, Default::default(), Default::default()).expect("policy");

    let mut sent_log: Vec<Action> = Vec::new();
    fn run(
        d: &mut Deployment<'_>,
        twin: &mut LockstepSim,
        policy: &mut RemotePolicy,
        sent_log: &mut Vec<Action>,
        steps: usize,
    ) -> (Action, Duration) {
        let mut last = None;
        for _ in 0..steps {
            let obs = twin.get_observation().expect("observation");
            let t = Instant::now();
            let cmd = d.step(&obs, policy);
            let took = t.elapsed();
            let sent = twin.send_action(&cmd).expect("send");
            d.applied(&sent);
            twin.advance(1.0 / 30.0).expect("advance");
            sent_log.push(sent);
            last = Some((cmd, took));
        }
        last.expect("steps")
    }

    for fault in [Mode::TextError, Mode::WrongShape, Mode::NaN, Mode::Short, Mode::Slow] {
        twin.reset("left", 1).expect("reset");
        let first = twin.get_observation().expect("observation");
        let mut d = Deployment::start(&kin, &first, task.subtasks.clone(), DeployOptions::default());
        *mode.lock().expect("mode") = Mode::Fine;
        run(&mut d, &mut twin, &mut policy, &mut sent_log, 25);
        assert!(d.status.fault.is_none(), "{fault:?}: healthy first: {:?}", d.status);
        let before = d.status.requests;
        let held_at = sent_log.last().copied().expect("sent");
        *mode.lock().expect("mode") = fault;
        // The next plan is due at step 30: the fault becomes visible in that step's reply.
        let (cmd, took) = run(&mut d, &mut twin, &mut policy, &mut sent_log, 6);
        let why = d.status.fault.clone().unwrap_or_else(|| panic!("{fault:?}: no fault: {:?}", d.status));
        eprintln!("{fault:?}: {why} (hold sent {:.0} ms after the request)", took.as_secs_f64() * 1e3);
        assert_eq!(cmd.chassis, ChassisTwist::default(), "{fault:?}: the chassis stops");
        for (i, (a, b)) in cmd.joint_targets.iter().zip(held_at.joint_targets.iter()).enumerate() {
            assert!((a - b).abs() < 0.05, "{fault:?}: joint {i} moved from its last command: {b} → {a}");
        }
        // The plan was due at step 30, the last of these six: the command of the very step
        // whose reply was faulty is already the hold (0 ms of robot time; the wall time the
        // step took, reply wait included, is printed above, not asserted).
        assert_eq!(d.status.step, 31, "{fault:?}");
        // It stays stopped: no new requests until resumed.
        run(&mut d, &mut twin, &mut policy, &mut sent_log, 20);
        assert_eq!(d.status.requests, before + 1, "{fault:?}: asked again while faulted");
        *mode.lock().expect("mode") = Mode::Fine;
        if fault == Mode::Slow {
            // The late reply arrives after the timeout and is discarded, never executed.
            std::thread::sleep(Duration::from_millis(400));
        }
        d.resume();
        run(&mut d, &mut twin, &mut policy, &mut sent_log, 15);
        assert!(d.status.fault.is_none(), "{fault:?}: resumes when asked: {:?}", d.status);
        if fault == Mode::Slow {
            assert!(d.status.policy.discarded_late >= 1, "the status counts the discarded reply: {:?}", d.status);
        }
    }
    assert!(policy.client.stats().discarded_late >= 1, "{:?}", policy.client.stats());

    // The server dies mid-episode: hold; it comes back: autonomy resumes only when asked.
    twin.reset("left", 2).expect("reset");
    let first = twin.get_observation().expect("observation");
    let mut d = Deployment::start(&kin, &first, task.subtasks.clone(), DeployOptions::default());
    run(&mut d, &mut twin, &mut policy, &mut sent_log, 15);
    let addr = url.trim_start_matches("ws://").to_owned();
    drop(served);
    run(&mut d, &mut twin, &mut policy, &mut sent_log, 20);
    assert!(d.status.fault.is_some(), "{:?}", d.status);
    let (again, _) = Served::start(&addr, mode.clone());
    served = again;
    run(&mut d, &mut twin, &mut policy, &mut sent_log, 10);
    assert!(d.status.fault.is_some(), "still holding until resumed");
    std::thread::sleep(Duration::from_millis(2100)); // past the client's back-off
    d.resume();
    run(&mut d, &mut twin, &mut policy, &mut sent_log, 15);
    assert!(d.status.fault.is_none(), "{:?}", d.status);
    drop(served);

    // Every command the twin received was inside the position limits, and finite.
    for a in &sent_log {
        for (l, q) in limits.joints.iter().zip(a.joint_targets.iter()) {
            assert!(q.is_finite() && l.contains(*q, 1e-9), "{}: {q}", l.name);
        }
    }
}
