//! Camera JPEGs decoded on worker threads while the episode file is read, handed back in the
//! order they were sent: JPEG decoding is most of an export's work, and the file scan, the
//! encoders (their own processes) and the decoders then share the cores.

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::Scope;

/// A decoded image, and how many consecutive frames of its camera show it.
pub struct Decoded {
    pub camera: usize,
    pub rgb: Vec<u8>,
    pub repeats: usize,
}

/// A pool of decoding threads living in a [`std::thread::scope`].
pub struct DecodePool {
    jobs: Vec<SyncSender<Vec<u8>>>,
    results: Vec<Receiver<Result<Vec<u8>, String>>>,
    /// Per job sent and not yet taken: its camera and the frames that show it.
    pending: VecDeque<(usize, usize)>,
    sent: usize,
    taken: usize,
}

impl DecodePool {
    /// Starts `workers` threads (at least one) decoding to `size`×`size` RGB.
    pub fn new<'scope>(scope: &'scope Scope<'scope, '_>, workers: usize, size: u32) -> Self {
        let (mut jobs, mut results) = (Vec::new(), Vec::new());
        for _ in 0..workers.max(1) {
            let (job_tx, job_rx) = sync_channel::<Vec<u8>>(4);
            let (out_tx, out_rx) = sync_channel(4);
            scope.spawn(move || {
                for jpeg in job_rx {
                    let mut rgb = Vec::new();
                    let r = asa_image::decode_resized(&jpeg, size, &mut rgb).map(|()| rgb);
                    if out_tx.send(r).is_err() {
                        break;
                    }
                }
            });
            jobs.push(job_tx);
            results.push(out_rx);
        }
        Self { jobs, results, pending: VecDeque::new(), sent: 0, taken: 0 }
    }

    /// Queues `jpeg` of `camera` (shown by one frame so far).
    pub fn submit(&mut self, camera: usize, jpeg: Vec<u8>) -> Result<(), String> {
        let w = self.sent % self.jobs.len();
        self.jobs[w].send(jpeg).map_err(|_| "a JPEG decoder thread stopped".to_owned())?;
        self.sent += 1;
        self.pending.push_back((camera, 1));
        Ok(())
    }

    /// One more frame shows `camera`'s newest image; false when that image was already taken.
    pub fn repeat_last(&mut self, camera: usize) -> bool {
        match self.pending.iter_mut().rev().find(|p| p.0 == camera) {
            Some(p) => {
                p.1 += 1;
                true
            }
            None => false,
        }
    }

    /// Images sent and not yet taken.
    pub fn in_flight(&self) -> usize {
        self.pending.len()
    }

    /// The oldest image not yet taken (waiting for it), or `None` when none is in flight.
    pub fn take(&mut self) -> Result<Option<Decoded>, String> {
        let Some((camera, repeats)) = self.pending.pop_front() else { return Ok(None) };
        let w = self.taken % self.results.len();
        let rgb = self.results[w].recv().map_err(|_| "a JPEG decoder thread stopped".to_owned())??;
        self.taken += 1;
        Ok(Some(Decoded { camera, rgb, repeats }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jpeg(shade: u8) -> Vec<u8> {
        let rgb: Vec<u8> = (0..32 * 32).flat_map(|_| [shade, shade, shade]).collect();
        let mut out = Vec::new();
        jpeg_encoder::Encoder::new(&mut out, 90).encode(&rgb, 32, 32, jpeg_encoder::ColorType::Rgb).expect("encode");
        out
    }

    #[test]
    fn images_come_back_in_order_with_their_repeats() {
        std::thread::scope(|s| {
            let mut pool = DecodePool::new(s, 3, 16);
            for k in 0..10u8 {
                pool.submit(usize::from(k % 2), jpeg(k * 20)).expect("submit");
            }
            assert!(pool.repeat_last(1), "camera 1's last image is still in flight");
            let mut got = Vec::new();
            while let Some(d) = pool.take().expect("decoded") {
                got.push((d.camera, d.rgb[0], d.repeats));
            }
            assert_eq!(got.len(), 10);
            for (k, (camera, shade, repeats)) in got.into_iter().enumerate() {
                assert_eq!(camera, k % 2);
                assert!((i32::from(shade) - k as i32 * 20).abs() <= 3, "image {k} is shade {shade}");
                assert_eq!(repeats, if k == 9 { 2 } else { 1 });
            }
            assert!(!pool.repeat_last(0), "nothing in flight");
        });
    }

    #[test]
    fn a_bad_jpeg_is_an_error_not_a_hang() {
        std::thread::scope(|s| {
            let mut pool = DecodePool::new(s, 2, 16);
            pool.submit(0, b"not a jpeg".to_vec()).expect("submit");
            assert!(pool.take().is_err());
        });
    }
}
