use asa_train::ModelPolicy;
use asa_train::data::{self, LoadOptions, history};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let pol = ModelPolicy::load(std::path::Path::new(&a[1])).unwrap();
    let m = pol.config.model.clone();
    let d = data::load(
        std::path::Path::new(&a[2]),
        &LoadOptions { tasks: None, image_size: m.image_size, fovea: m.fovea },
        &mut |_, _| {},
    )
    .unwrap();
    let px = (m.image_size * m.image_size * 3) as usize;
    let mode = a.get(4).cloned().unwrap_or_default();
    {
        let n = d.episodes.len();
        let val = ((n as f64 * 0.15).round() as usize).clamp(1, n - 1);
        let mut order: Vec<usize> = (0..n).collect();
        let mut rng = asa_robot::rng::SplitMix64::new(0 ^ 0x7370_6c69);
        for i in (1..n).rev() {
            order.swap(i, rng.below(i as u64 + 1) as usize);
        }
        let mut v = order[..val].to_vec();
        v.sort();
        println!("val episodes (seed 0): {v:?}");
    }
    for ei in a[3].split(',').map(|x| x.parse::<usize>().unwrap()) {
        let e = &d.episodes[ei];
        let right = e.actions.iter().any(|x| x[28] < 0.5);
        let (h, g) = if right { (18, 28) } else { (9, 27) };
        let close = e.actions.iter().position(|x| x[g] < 0.5).unwrap_or(0);
        let switch = e.subtasks.iter().position(|&s| s == 1).unwrap_or(0);
        println!("episode {} len {} right {right} switch at {switch} close at {close}", e.index, e.len());
        let range: Vec<usize> = if mode == "search" {
            (0..(switch + 60).min(e.len())).step_by(6).collect()
        } else {
            (switch..e.len()).step_by(15).collect()
        };
        let mut err = 0f32;
        let mut n = 0;
        for f in range {
            let sub = if mode == "search" { 0 } else { e.subtasks[f] };
            let start = if mode == "search" { 0 } else { e.subtask_start[f] };
            let hf = history(f, start, m.frames(), m.history_stride);
            let hs = history(f, start, m.states(), m.history_stride);
            let frames: Vec<&[u8]> = hf.iter().map(|&i| &e.frames[i * px..(i + 1) * px]).collect();
            let states: Vec<_> = hs.iter().map(|&i| e.states[i]).collect();
            let fb = (m.fovea * m.fovea * 3) as usize;
            let fov = (fb > 0).then(|| &e.foveas[f * fb..(f + 1) * fb]);
            let (acts, score) = pol.infer(&frames, fov, &states, sub).unwrap();
            let s = &e.states[f];
            let yaw = s[4].atan2(s[3]);
            let t9 = &e.actions[(f + 9).min(e.len() - 1)];
            let p = |v: &[f32]| format!("({:.3},{:.3},{:.3}) g{:.2}", v[h], v[h + 1], v[h + 2], v[g]);
            let d9 = ((acts[9][h] - t9[h]).powi(2)
                + (acts[9][h + 1] - t9[h + 1]).powi(2)
                + (acts[9][h + 2] - t9[h + 2]).powi(2))
            .sqrt();
            err += d9;
            n += 1;
            let py = acts[9][4].atan2(acts[9][3]);
            let ty = t9[4].atan2(t9[3]);
            println!(
                "f {f:3} sub {sub} lab {:.0} score {score:.2} yaw {yaw:5.2} yaw+9 true {ty:5.2} pred {py:5.2} | now {} true+9 {} pred+9 {} err {:.3}",
                e.labels[f],
                p(s),
                p(t9),
                p(&acts[9]),
                d9
            );
        }
        println!("mean hand error at +9: {:.3} m", err / n as f32);
    }
}
