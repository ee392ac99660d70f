//! [`WriterThread`]: frame files written on a thread of their own, so that the solver steps
//! on to the next frame while the last one's particles and mesh go to disk. Each file is
//! still written atomically (by the writers of `sph_core::io`), and a failed write stops the
//! run at the next frame. (The viewer's `FrameWriter` is another thing: it renders pictures.)

use anyhow::{anyhow, Result};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

type Job = Box<dyn FnOnce() -> Result<()> + Send>;

/// What the thread did.
pub struct Written {
    /// Frames whose files were all written.
    pub frames: u32,
    /// Time spent writing them.
    pub busy: Duration,
    /// The error that stopped it, if one did.
    pub error: Option<anyhow::Error>,
}

/// The thread that writes `sph run`'s frame files, one frame at a time, in order.
pub struct WriterThread {
    jobs: Option<SyncSender<Job>>,
    thread: Option<JoinHandle<Written>>,
}

impl WriterThread {
    pub fn new() -> Result<Self> {
        // A rendezvous channel: the thread takes a frame only once it has written the last,
        // so no more than one frame waits in memory besides the one being written.
        let (tx, rx) = sync_channel::<Job>(0);
        let thread = std::thread::Builder::new()
            .name("sph-frame-writer".into())
            .spawn(move || {
                let mut w = Written {
                    frames: 0,
                    busy: Duration::ZERO,
                    error: None,
                };
                for job in rx {
                    let t = Instant::now();
                    let r = job();
                    w.busy += t.elapsed();
                    match r {
                        Ok(()) => w.frames += 1,
                        Err(e) => {
                            w.error = Some(e);
                            break;
                        }
                    }
                }
                w
            })?;
        Ok(Self {
            jobs: Some(tx),
            thread: Some(thread),
        })
    }

    /// Hands one frame's files to the thread, once it has written the previous frame's; the
    /// error of an earlier frame, if one failed.
    pub fn write(&mut self, job: impl FnOnce() -> Result<()> + Send + 'static) -> Result<()> {
        let tx = self.jobs.as_ref().expect("the writer is not finished");
        if tx.send(Box::new(job)).is_err() {
            let w = self.join();
            return Err(w
                .error
                .unwrap_or_else(|| anyhow!("the frame writer thread stopped")));
        }
        Ok(())
    }

    /// Waits until every frame handed over is written (or one failed).
    pub fn finish(mut self) -> Written {
        self.join()
    }

    fn join(&mut self) -> Written {
        self.jobs = None;
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(w)) => w,
            Some(Err(_)) => Written {
                frames: 0,
                busy: Duration::ZERO,
                error: Some(anyhow!("the frame writer thread panicked")),
            },
            None => Written {
                frames: 0,
                busy: Duration::ZERO,
                error: Some(anyhow!("the frame writer was already finished")),
            },
        }
    }
}

impl Drop for WriterThread {
    /// A run that ends on an error still lets the frames handed over reach their files.
    fn drop(&mut self) {
        if self.thread.is_some() {
            self.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    #[test]
    fn frames_are_written_in_order_and_a_failure_stops_the_rest() {
        let log = Arc::new(Mutex::new(Vec::new()));
        let mut w = WriterThread::new().unwrap();
        for k in 0..5u32 {
            let log = log.clone();
            w.write(move || {
                std::thread::sleep(Duration::from_millis(2 * (5 - k) as u64));
                log.lock().unwrap().push(k);
                Ok(())
            })
            .unwrap();
        }
        let done = w.finish();
        assert_eq!(done.frames, 5);
        assert!(done.error.is_none());
        assert!(done.busy >= Duration::from_millis(20));
        assert_eq!(*log.lock().unwrap(), [0, 1, 2, 3, 4]);

        // Frame 1 fails: frame 2 may still be taken, never written; the error comes back by
        // the next hand-over or by finish, and the frames before it count.
        let mut w = WriterThread::new().unwrap();
        let ran = Arc::new(Mutex::new(Vec::new()));
        let mut first_error = None;
        for k in 0..4u32 {
            let ran = ran.clone();
            let r = w.write(move || {
                ran.lock().unwrap().push(k);
                if k == 1 {
                    Err(anyhow!("disk full at frame {k}"))
                } else {
                    Ok(())
                }
            });
            if let Err(e) = r {
                first_error = Some(e);
                break;
            }
        }
        let error = match first_error {
            Some(e) => e,
            None => {
                let done = w.finish();
                assert_eq!(done.frames, 1);
                done.error.unwrap()
            }
        };
        assert_eq!(error.to_string(), "disk full at frame 1");
        assert_eq!(*ran.lock().unwrap(), [0, 1]);
    }
}
