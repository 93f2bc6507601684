//! The camera the host hands to `prepare`: a view and a perspective projection (wgpu's 0..1
//! depth range), with an orbit constructor for viewers and the headless renderer.

use glam::{Mat4, Vec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    /// Looks at `target` from `distance` away; `yaw` turns about +Y, `pitch` raises the eye
    /// (radians). Near and far planes bracket a scene of about `distance` in size.
    pub fn orbit(target: Vec3, distance: f32, yaw: f32, pitch: f32, fov_y: f32) -> Camera {
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        Camera {
            eye: target + dir * distance,
            target,
            up: Vec3::Y,
            fov_y,
            near: distance * 0.01,
            far: distance * 10.0,
        }
    }

    /// An orbit camera at `distance_factor` × the distance that fits a bounding sphere in view.
    pub fn framing(
        (min, max): (Vec3, Vec3),
        yaw: f32,
        pitch: f32,
        fov_y: f32,
        distance_factor: f32,
    ) -> Camera {
        let centre = (min + max) * 0.5;
        let radius = ((max - min).length() * 0.5).max(1e-6);
        let fit = radius / (fov_y * 0.5).sin();
        Camera::orbit(centre, fit * distance_factor, yaw, pitch, fov_y)
    }

    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye, self.target, self.up)
    }

    pub fn projection(&self, aspect: f32) -> Mat4 {
        Mat4::perspective_rh(self.fov_y, aspect.max(1e-6), self.near, self.far)
    }
}
