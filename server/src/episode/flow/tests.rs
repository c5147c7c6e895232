use std::time::Duration;

use super::*;
use asa_recorder::{EpisodeWriterOptions, Topic};
use asa_robot::tasks::TaskCatalog;

fn flow(dir: &Path, task: &str, seed: u64) -> EpisodeFlow {
    flow_seeded(dir, task, seed, true)
}

/// `seed_given`: as with `--episode-seed` (else as if the seed came from the clock).
fn flow_seeded(dir: &Path, task: &str, seed: u64, seed_given: bool) -> EpisodeFlow {
    let task = TaskCatalog::builtin().expect("catalog").task(task).expect("task").clone();
    let mut o = FlowOptions::new(dir.to_path_buf(), task, "test-robot".into());
    o.seed = seed;
    o.seed_given = seed_given;
    o.writer = EpisodeWriterOptions { sync_on_finish: false, urdf: None, ..Default::default() };
    EpisodeFlow::new(o).expect("flow")
}

/// What the HTTP handler does for start, without the HTTP.
fn start(f: &mut EpisodeFlow, t: u64) {
    let meta = f.begin_start(t).expect("begin start");
    let w = EpisodeWriter::create(&f.options().data, &meta, &f.options().writer).map_err(|e| e.to_string());
    f.finish_start(w, meta, t + 1).expect("finish start");
}

fn end(f: &mut EpisodeFlow, outcome: Outcome, t: u64) {
    let (w, meta) = f.end(outcome, t, true).expect("end");
    f.finishing(w.finish_in_background(meta));
}

fn wait_finished(f: &mut EpisodeFlow) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while f.finishing_count() > 0 {
        assert!(Instant::now() < deadline, "finish did not complete");
        std::thread::sleep(Duration::from_millis(5));
        f.reap();
    }
}

#[test]
fn one_episode_through_the_protocol_is_recorded_with_its_draw_and_marks() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut f = flow(dir.path(), "croissant_search", 7);
    assert_eq!(f.phase(), Phase::Idle);
    assert!(!f.view().blind);

    f.next(100).expect("next");
    let v = f.view();
    assert_eq!((v.state, v.blind, v.recording), (Phase::Prompt, true, false));
    let config = v.config.clone().expect("a drawn config");
    assert!(v.prompt.as_deref().is_some_and(|p| p.contains(&config.to_uppercase())), "{:?}", v.prompt);
    assert!(f.blind_flag().load(Ordering::SeqCst));
    let (scene, _seed) = f.take_scene_request().expect("the twin is asked to set the scene up");
    assert_eq!(scene, config);
    assert!(f.take_scene_request().is_none(), "taken once");
    f.scene_set_up("sim", true);
    // A second `next` while prompting changes nothing (no draw is thrown away).
    f.next(101).expect("idempotent");
    assert_eq!(f.view().draw_index, Some(0));

    f.ready(200).expect("ready");
    start(&mut f, 300);
    let v = f.view();
    assert_eq!((v.state, v.blind, v.recording), (Phase::Running, false, true));
    assert!(!f.blind_flag().load(Ordering::SeqCst), "the view is granted with the recording");
    assert_eq!(v.subtask_instruction.as_deref(), Some(v.subtasks[0].as_str()));
    f.mark(400, true).expect("mark");
    assert_eq!(f.view().subtask_index, 1);
    end(&mut f, Outcome::Success, 500);

    // The next prompt follows at once, without waiting on the finish.
    let v = f.view();
    assert_eq!((v.state, v.blind, v.draw_index), (Phase::Prompt, true, Some(1)));
    assert_eq!(v.counts[&config].done, 1);
    wait_finished(&mut f);
    let last = f.view().last.expect("last episode");
    assert!(last.finished && last.error.is_none(), "{last:?}");
    let file = last.file.expect("file");
    assert!(file.starts_with(dir.path().join("episodes/croissant_search")), "{}", file.display());
    assert_eq!(file.extension().and_then(|e| e.to_str()), Some("mcap"));

    let info = asa_recorder::inspect(&file).expect("inspect");
    let m = info.metadata.expect("metadata");
    assert_eq!((m.task.as_str(), m.config.as_str(), m.seed, m.draw_index), ("croissant_search", config.as_str(), 7, 0));
    assert_eq!(m.outcome, Some(Outcome::Success));
    assert!(m.complete);
    assert_eq!(m.timestamps.prompt_ns, Some(100));
    assert_eq!(m.timestamps.ready_ns, Some(200));
    assert_eq!(m.timestamps.start_ns, m.timestamps.view_granted_ns, "view granted at the instant recording starts");
    assert_eq!(m.timestamps.marks_ns, vec![400]);
    assert_eq!(m.extra["set_up_by"], "sim");
    let events = info.topics.iter().find(|t| t.topic == Topic::EpisodeEvents.name()).expect("events topic");
    assert_eq!(events.count, 4, "recording started, view granted, boundary, outcome");
}

#[test]
fn steps_out_of_order_are_refused_and_change_nothing() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut f = flow(dir.path(), "ring_peg", 1);
    for r in [f.ready(1), f.begin_start(1).map(|_| ()), f.mark(1, true), f.end(Outcome::Success, 1, true).map(|_| ())] {
        assert!(matches!(r, Err(FlowError::NotNow { phase: "idle", .. })), "{r:?}");
    }
    // The A button outside an episode is counted, never refused.
    f.mark(1, false).expect("A in free teleop");
    assert_eq!(f.view().subtask_marks, 1);
    f.next(2).expect("next");
    assert!(matches!(f.begin_start(3), Err(FlowError::NotNow { phase: "prompt", .. })), "start needs ready");
    f.ready(3).expect("ready");
    start(&mut f, 4);
    assert!(matches!(f.next(5), Err(FlowError::NotNow { phase: "running", .. })));
    assert!(matches!(f.ready(5), Err(FlowError::NotNow { .. })));
    assert_eq!(f.phase(), Phase::Running);
}

#[test]
fn a_discarded_episode_goes_to_the_trash_and_is_not_counted_done() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut f = flow(dir.path(), "cylinder_hunt", 3);
    f.next(1).expect("next");
    f.ready(2).expect("ready");
    start(&mut f, 3);
    end(&mut f, Outcome::Discard, 4);
    wait_finished(&mut f);
    let last = f.view().last.expect("last");
    let file = last.file.expect("file");
    assert!(file.starts_with(dir.path().join("trash")), "{}", file.display());
    assert!(file.exists());
    assert!(f.view().counts.values().all(|c| c.done == 0));
    assert_eq!(f.view().episodes_ended, 1);
}

#[test]
fn a_writer_that_cannot_be_created_leaves_the_flow_ready_with_the_error_shown() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut f = flow(dir.path(), "croissant_search", 5);
    f.next(1).expect("next");
    f.ready(2).expect("ready");
    let meta = f.begin_start(3).expect("begin");
    let r = f.finish_start(Err("disk full".into()), meta, 4);
    assert!(matches!(r, Err(FlowError::Recorder(_))));
    let v = f.view();
    assert_eq!(v.state, Phase::Ready);
    assert!(v.blind);
    assert!(v.error.as_deref().is_some_and(|e| e.contains("disk full")));
}

/// The realised distribution of prompted configs tracks the target within one block.
#[test]
fn forty_prompts_match_the_target_distribution_within_one_block() {
    let dir = tempfile::tempdir().expect("tmp");
    for task in ["croissant_search", "can_disposal", "ring_peg"] {
        let mut f = flow(dir.path(), task, 11);
        for i in 0..40 {
            f.next(i).expect("next");
            f.ready(i).expect("ready");
            let meta = f.begin_start(i).expect("begin");
            // No disk needed to count draws: an in-memory writer.
            let w = EpisodeWriter::with_sink(std::io::Cursor::new(Vec::new()), &meta, &f.options().writer)
                .map_err(|e| e.to_string());
            f.finish_start(w, meta, i).expect("start");
            let (w, meta) = f.end(Outcome::Failure, i, false).expect("end");
            drop(w.finish_in_background(meta));
        }
        let v = f.view();
        let block = f.options().block_size as f64;
        for (config, c) in &v.counts {
            let expected = c.target * 40.0;
            assert!((c.drawn as f64 - expected).abs() <= block, "{task}/{config}: {} vs {expected}", c.drawn);
            // With 40 = 4 whole blocks, largest remainder keeps it within one episode.
            assert!((c.drawn as f64 - expected).abs() <= 1.0, "{task}/{config}: {} vs {expected}", c.drawn);
        }
        assert_eq!(v.counts.values().map(|c| c.drawn).sum::<u64>(), 40);
    }
}

/// A disk that fills up after `room` bytes.
struct FullDisk {
    inner: std::io::Cursor<Vec<u8>>,
    room: usize,
}

impl std::io::Write for FullDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.inner.get_ref().len() + buf.len() > self.room {
            return Err(std::io::Error::new(std::io::ErrorKind::StorageFull, "No space left on device"));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for FullDisk {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

impl asa_recorder::EpisodeSink for FullDisk {}

/// A full disk mid-episode: the flow shows the error to the pages (and so the operator's
/// HUD), the episode ends as incomplete, and the protocol goes on to the next prompt.
#[test]
fn a_full_disk_marks_the_episode_incomplete_and_the_protocol_goes_on() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut f = flow(dir.path(), "croissant_search", 2);
    f.next(1).expect("next");
    f.ready(2).expect("ready");
    let meta = f.begin_start(3).expect("begin");
    let sink = FullDisk { inner: std::io::Cursor::new(Vec::new()), room: 64 << 10 };
    let w = EpisodeWriter::with_sink(sink, &meta, &f.options().writer).map_err(|e| e.to_string());
    f.finish_start(w, meta, 4).expect("start");
    let frame = vec![0xAB; 20_000];
    let deadline = Instant::now() + Duration::from_secs(10);
    while f.view().error.is_none() {
        assert!(Instant::now() < deadline, "the write error never showed");
        if let Some(w) = f.writer() {
            w.log(Topic::HeadCamera, 10, 10, frame.clone());
            w.phase_boundary();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let v = f.view();
    assert!(v.error.as_deref().is_some_and(|e| e.contains("No space left")), "{:?}", v.error);
    assert_eq!(v.recorder.state, Some(WriterState::Failed));
    end(&mut f, Outcome::Success, 5);
    wait_finished(&mut f);
    let v = f.view();
    assert_eq!(v.state, Phase::Prompt, "the next prompt follows");
    let last = v.last.expect("last");
    assert!(last.finished && last.error.is_some(), "{last:?}");
    assert!(v.error.as_deref().is_some_and(|e| e.contains("incomplete")), "{:?}", v.error);
}

/// One recorded episode: prompt (already drawn), ready, start, end; returns its config.
fn record_one(f: &mut EpisodeFlow, t: u64, outcome: Outcome) -> String {
    f.next(t).expect("next");
    let config = f.view().config.expect("drawn");
    f.ready(t + 1).expect("ready");
    start(f, t + 2);
    end(f, outcome, t + 3);
    config
}

#[test]
fn a_restart_continues_the_saved_sequence_and_offers_an_unrecorded_draw_again() {
    let dir = tempfile::tempdir().expect("tmp");
    let task = "ring_peg";
    // The uninterrupted sequence for seed 11.
    let configs: Vec<(String, f64)> = TaskCatalog::builtin()
        .expect("catalog")
        .task(task)
        .expect("task")
        .configs
        .iter()
        .map(|c| (c.name.clone(), c.weight))
        .collect();
    let mut reference = PermutedBlocks::new(&configs, 10, 11).expect("blocks");
    let expected: Vec<String> = (0..20).map(|_| reference.next_draw().config).collect();

    let mut got = Vec::new();
    let mut f = flow(dir.path(), task, 11);
    for i in 0..7 {
        got.push(record_one(&mut f, 1000 * i, if i == 3 { Outcome::Discard } else { Outcome::Success }));
    }
    // The eighth is drawn (prompted) but the server stops before it is recorded.
    f.next(9000).expect("next");
    let offered = f.view().config.expect("drawn");
    let (_, scene_seed) = f.take_scene_request().expect("scene");
    wait_finished(&mut f);
    drop(f);

    // A restart without --episode-seed: a fresh clock seed, yet the saved sequence goes on.
    let mut g = flow_seeded(dir.path(), task, 999, false);
    let v = g.view();
    assert_eq!((v.seed, v.resumed_at_draw), (11, Some(7)), "continued at the first unrecorded draw");
    let counts: u64 = v.counts.values().map(|c| c.drawn).sum();
    let done: u64 = v.counts.values().map(|c| c.done).sum();
    assert_eq!((counts, done), (7, 6), "earlier runs' episodes counted (one was discarded)");
    g.next(10_000).expect("next");
    assert_eq!(g.view().config.as_deref(), Some(offered.as_str()), "the unrecorded draw is offered again");
    assert_eq!(g.take_scene_request().map(|s| s.1), Some(scene_seed), "with the same scene");
    g.ready(10_001).expect("ready");
    start(&mut g, 10_002);
    end(&mut g, Outcome::Success, 10_003);
    got.push(offered);
    for i in 0..12 {
        got.push(record_one(&mut g, 20_000 + 1000 * i, Outcome::Failure));
    }
    assert_eq!(got, expected, "the restart changed nothing in the sequence");
    wait_finished(&mut g);
    drop(g);

    // The same seed asked for explicitly continues too; a different one starts anew.
    assert_eq!(flow(dir.path(), task, 11).view().resumed_at_draw, Some(20));
    let h = flow(dir.path(), task, 5);
    assert_eq!((h.view().seed, h.view().resumed_at_draw), (5, None));
    drop(h);
    // A damaged file is set aside, not lost, and the task starts a new sequence.
    let path = super::sequence::path(dir.path(), task);
    std::fs::write(&path, b"not json").expect("damage");
    let k = flow_seeded(dir.path(), task, 5, false);
    assert_eq!((k.view().seed, k.view().resumed_at_draw), (5, None));
    assert_eq!(std::fs::read(path.with_extension("json.damaged")).expect("kept aside"), b"not json");
}
