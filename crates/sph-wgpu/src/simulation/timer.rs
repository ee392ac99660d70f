//! Per-stage GPU timing through timestamp queries: a timed step gives each stage its own
//! compute pass between two timestamps.

use crate::error::GpuError;
use crate::readback::map_and_read;
use std::sync::Mutex;

/// GPU time per stage, from timestamp queries.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuStageTimes {
    /// (stage name, milliseconds per step), in step order.
    pub per_step_ms: Vec<(&'static str, f64)>,
    /// Steps the times are averaged over.
    pub steps: u32,
}

impl GpuStageTimes {
    /// Sum over the stages \[ms per step\].
    pub fn total_ms(&self) -> f64 {
        self.per_step_ms.iter().map(|(_, t)| t).sum()
    }
}

pub(crate) struct Timer {
    pub set: wgpu::QuerySet,
    capacity: u32,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
    /// Stages a step records (the fluid's, and the boundary's with obstacles).
    per_step: u32,
    /// The stage of each query pair written by the last step.
    last: Mutex<Option<Vec<&'static str>>>,
}

impl Timer {
    /// A timer for steps of `stages` stages and up to `max_substeps` substeps; `None` without
    /// `TIMESTAMP_QUERY`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        max_substeps: u32,
        stages: u32,
    ) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let per_step = 2 * stages;
        let capacity =
            (per_step * max_substeps.max(1)).min(wgpu::QUERY_SET_MAX_QUERIES / per_step * per_step);
        let bytes = capacity as u64 * 8;
        let buffer = |label: &str, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        Some(Self {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("sph.timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: capacity,
            }),
            capacity,
            resolve: buffer("sph.timestamps.resolve", U::QUERY_RESOLVE | U::COPY_SRC),
            readback: buffer("sph.timestamps.readback", U::MAP_READ | U::COPY_DST),
            period_ns: queue.get_timestamp_period() as f64,
            per_step: stages,
            last: Mutex::new(None),
        })
    }

    /// How many of `substeps` steps fit the query set.
    pub fn timed_steps(&self, substeps: u32) -> u32 {
        (self.capacity / (2 * self.per_step)).min(substeps)
    }

    /// Records the resolve and copy of the queries of `timed` (one pair per stage, in order).
    pub fn finish(&self, encoder: &mut wgpu::CommandEncoder, timed: Vec<&'static str>) {
        if timed.is_empty() {
            return;
        }
        let count = 2 * timed.len() as u32;
        encoder.resolve_query_set(&self.set, 0..count, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, count as u64 * 8);
        *self.last.lock().unwrap() = Some(timed);
    }

    /// The times of the last finished step, averaged over its timed substeps; `None` when no
    /// step was recorded since the last read.
    pub fn read(&self, device: &wgpu::Device) -> Result<Option<GpuStageTimes>, GpuError> {
        let Some(stages) = self.last.lock().unwrap().take() else {
            return Ok(None);
        };
        let raw: Vec<u64> =
            map_and_read(device, &self.readback, self.readback.size(), "timestamps")?;
        // Per stage name, in step order (the order of the first step's queries).
        let mut ms: Vec<(&'static str, f64)> = Vec::new();
        for (k, stage) in stages.iter().enumerate() {
            let (a, b) = (raw[2 * k], raw[2 * k + 1]);
            let dt = b.saturating_sub(a) as f64 * self.period_ns * 1e-6;
            match ms.iter_mut().find(|(n, _)| n == stage) {
                Some(m) => m.1 += dt,
                None => ms.push((stage, dt)),
            }
        }
        let timed_steps = (stages.len() / self.per_step as usize).max(1) as u32;
        Ok(Some(GpuStageTimes {
            per_step_ms: ms
                .iter()
                .map(|&(n, t)| (n, t / timed_steps as f64))
                .collect(),
            steps: timed_steps,
        }))
    }
}
