//! An orbit camera: it looks at a target from a distance, turned by yaw about the world's up
//! axis (+y, against gravity in every built-in scene) and tilted by pitch.

use glam::{Mat4, Vec3};

/// Vertical field of view of the default camera \[rad\] (45°).
pub const DEFAULT_FOV_Y: f32 = std::f32::consts::FRAC_PI_4;

/// Pitch stays this far from straight up or down, where the view's up vector degenerates.
const PITCH_LIMIT: f32 = 89.0 * std::f32::consts::PI / 180.0;

/// Orbit, pan and zoom around a target point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at \[m\].
    pub target: Vec3,
    /// Eye to target \[m\].
    pub distance: f32,
    /// Turn about +y \[rad\]; 0 looks along −z.
    pub yaw: f32,
    /// Tilt \[rad\]; positive looks down from above.
    pub pitch: f32,
    /// Vertical field of view \[rad\].
    pub fov_y: f32,
}

impl OrbitCamera {
    /// A camera that shows the whole box `min`..`max` at aspect ratio `aspect` (width/height),
    /// from the front, a little to the left and above, so that the floor, the fluid's depth
    /// and its free surface are all in view.
    pub fn framing(min: Vec3, max: Vec3, aspect: f32) -> Self {
        let mut cam = Self {
            target: 0.5 * (min + max),
            distance: 1.0,
            yaw: -30f32.to_radians(),
            pitch: 25f32.to_radians(),
            fov_y: DEFAULT_FOV_Y,
        };
        cam.fit(min, max, aspect);
        cam
    }

    /// Sets the distance to the nearest at which every corner of the box lies inside the
    /// view with a 5% margin on each side. Corner by corner: a point at r from the target
    /// is inside when |r·right| ≤ tan(fov_x/2)·(d − r·back), likewise vertically; a bounding
    /// sphere would leave long, flat boxes (the dam break's tank) small in the picture.
    pub fn fit(&mut self, min: Vec3, max: Vec3, aspect: f32) {
        let back = self.backward();
        let right = Vec3::Y.cross(back).normalize_or(Vec3::X);
        let up = back.cross(right);
        let ty = 0.95 * (0.5 * self.fov_y).tan();
        let tx = ty * aspect.max(1e-3);
        let size = (max - min).length().max(1e-6);
        let mut d = 0.0f32;
        for k in 0..8 {
            let corner = Vec3::select(
                glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0),
                max,
                min,
            );
            let r = corner - self.target;
            let along = r.dot(back);
            d = d
                .max(along + r.dot(right).abs() / tx)
                .max(along + r.dot(up).abs() / ty);
        }
        // Never inside the box, where the near plane would cut it.
        self.distance = d.max(0.6 * size);
    }

    /// The unit vector from the target to the eye.
    fn backward(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(-sy * cp, sp, cy * cp)
    }

    /// The eye's position \[m\].
    pub fn eye(&self) -> Vec3 {
        self.target + self.distance * self.backward()
    }

    /// World to view space.
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Y)
    }

    /// View to clip space (depth 0..1) at aspect ratio `aspect`. The near and far planes hug
    /// the scene around the target, so depth precision is spent where the particles are.
    pub fn proj(&self, aspect: f32) -> Mat4 {
        let near = (0.01 * self.distance).max(1e-4);
        let far = 100.0 * self.distance;
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect.max(1e-3), near, far)
    }

    /// Turns the camera by `dx`, `dy` pixels of mouse motion (right turns the scene right,
    /// down tilts the view down onto it).
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        const RAD_PER_PIXEL: f32 = 0.005;
        self.yaw -= dx * RAD_PER_PIXEL;
        self.pitch = (self.pitch + dy * RAD_PER_PIXEL).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Moves the target in the view plane so that the point under the cursor follows it, for
    /// `dx`, `dy` pixels in a viewport `height` pixels tall.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let back = self.backward();
        let right = Vec3::Y.cross(back).normalize_or(Vec3::X);
        let up = back.cross(right);
        let metres_per_pixel = 2.0 * self.distance * (0.5 * self.fov_y).tan() / height.max(1.0);
        self.target += (-dx * right + dy * up) * metres_per_pixel;
    }

    /// Moves towards the target by `steps` wheel notches (negative: away), 10% each.
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powf(steps)).clamp(1e-4, 1e4);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corners(min: Vec3, max: Vec3) -> Vec<Vec3> {
        (0..8)
            .map(|k| {
                Vec3::select(
                    glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0),
                    max,
                    min,
                )
            })
            .collect()
    }

    fn ndc(cam: &OrbitCamera, aspect: f32, p: Vec3) -> Vec3 {
        let clip = cam.proj(aspect) * cam.view() * p.extend(1.0);
        clip.truncate() / clip.w
    }

    #[test]
    fn default_framing_shows_the_whole_box_and_fills_the_view() {
        let (min, max) = (Vec3::ZERO, Vec3::new(0.8, 0.3, 0.03));
        for aspect in [0.5, 1.0, 16.0 / 9.0, 3.0] {
            let cam = OrbitCamera::framing(min, max, aspect);
            let pts: Vec<Vec3> = corners(min, max)
                .into_iter()
                .map(|p| ndc(&cam, aspect, p))
                .collect();
            for p in &pts {
                assert!(p.x.abs() < 1.0 && p.y.abs() < 1.0, "{aspect}: {p}");
                assert!(p.z > 0.0 && p.z < 1.0, "{aspect}: depth {}", p.z);
            }
            // Not a speck in the middle: the box spans a good part of the narrower side.
            let span_x = pts.iter().map(|p| p.x).fold(f32::MIN, f32::max)
                - pts.iter().map(|p| p.x).fold(f32::MAX, f32::min);
            let span_y = pts.iter().map(|p| p.y).fold(f32::MIN, f32::max)
                - pts.iter().map(|p| p.y).fold(f32::MAX, f32::min);
            assert!(span_x.max(span_y) > 1.0, "{aspect}: {span_x} {span_y}");
        }
    }

    #[test]
    fn default_camera_looks_down_from_above() {
        let cam = OrbitCamera::framing(Vec3::ZERO, Vec3::ONE, 1.0);
        assert!(cam.eye().y > 1.0);
        // The box's top face is nearer the top of the picture than its floor.
        let top = ndc(&cam, 1.0, Vec3::new(0.5, 1.0, 0.5));
        let floor = ndc(&cam, 1.0, Vec3::new(0.5, 0.0, 0.5));
        assert!(top.y > floor.y);
    }

    #[test]
    fn orbit_keeps_the_distance_and_the_target_centred() {
        let mut cam = OrbitCamera::framing(Vec3::ZERO, Vec3::ONE, 1.0);
        let d = cam.distance;
        cam.orbit(300.0, -120.0);
        assert!((cam.eye().distance(cam.target) - d).abs() < 1e-5 * d);
        let c = ndc(&cam, 1.0, cam.target);
        assert!(c.x.abs() < 1e-5 && c.y.abs() < 1e-5);
        cam.orbit(0.0, 1e6);
        assert!(cam.pitch <= PITCH_LIMIT);
        assert!(cam.view().is_finite());
    }

    #[test]
    fn pan_moves_the_target_across_the_view_only() {
        let mut cam = OrbitCamera::framing(Vec3::ZERO, Vec3::ONE, 1.0);
        let before = cam;
        cam.pan(100.0, 50.0, 600.0);
        let moved = cam.target - before.target;
        assert!(moved.length() > 0.0);
        assert!(moved.dot(before.backward()).abs() < 1e-5);
        // The old target now lies left of and below the centre: it follows the cursor.
        let old = ndc(&cam, 1.0, before.target);
        assert!(old.x > 0.0 && old.y < 0.0, "{old}");
    }

    #[test]
    fn zoom_in_and_out_cancel() {
        let mut cam = OrbitCamera::framing(Vec3::ZERO, Vec3::ONE, 1.0);
        let d = cam.distance;
        cam.zoom(3.0);
        assert!(cam.distance < d);
        cam.zoom(-3.0);
        assert!((cam.distance - d).abs() < 1e-5 * d);
    }
}
