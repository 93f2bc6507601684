//! The camera the host hands to `prepare`: a view and a perspective or orthographic projection
//! (wgpu's 0..1 depth range), with an orbit constructor for viewers and the headless renderer,
//! and the standard views of a technical drawing.

use glam::{Mat4, Vec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    pub projection: Projection,
    pub near: f32,
    pub far: f32,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Vertical field of view, radians.
    Perspective { fov_y: f32 },
    /// Height of the view in world units (its width follows the aspect ratio): parallel lines
    /// stay parallel and sizes do not change with distance, as in a technical drawing.
    Orthographic { height: f32 },
}

/// The views of a technical drawing: the six sides and the isometric view, seen along a
/// coordinate axis (glTF's +Y up, +Z front) or along the cube's diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    Front,
    Back,
    Left,
    Right,
    Top,
    Bottom,
    Isometric,
}

impl View {
    pub const ALL: [View; 7] = [
        View::Front,
        View::Back,
        View::Left,
        View::Right,
        View::Top,
        View::Bottom,
        View::Isometric,
    ];

    /// Its name on the command line: front, back, left, right, top, bottom, iso.
    pub fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Back => "back",
            View::Left => "left",
            View::Right => "right",
            View::Top => "top",
            View::Bottom => "bottom",
            View::Isometric => "iso",
        }
    }

    pub fn from_name(name: &str) -> Option<View> {
        View::ALL.into_iter().find(|v| v.name() == name)
    }

    /// (yaw, pitch) of `Camera::orbit` that looks from this side.
    pub fn angles(self) -> (f32, f32) {
        use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
        match self {
            View::Front => (0.0, 0.0),
            View::Back => (PI, 0.0),
            View::Left => (-FRAC_PI_2, 0.0),
            View::Right => (FRAC_PI_2, 0.0),
            View::Top => (0.0, FRAC_PI_2),
            View::Bottom => (0.0, -FRAC_PI_2),
            // Along the diagonal of a cube: 35.26° above the horizontal.
            View::Isometric => (FRAC_PI_4, (1.0f32 / 2.0f32.sqrt()).atan()),
        }
    }
}

impl Camera {
    /// Looks at `target` from `distance` away; `yaw` turns about +Y, `pitch` raises the eye
    /// (radians). Near and far planes bracket a scene of about `distance` in size. Looking
    /// straight down (or up), the image's up is −Z (or +Z): the model's back at the top of a
    /// top view, as a drawing's plan has it.
    pub fn orbit(target: Vec3, distance: f32, yaw: f32, pitch: f32, fov_y: f32) -> Camera {
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        let up = if dir.cross(Vec3::Y).length_squared() < 1e-8 {
            Vec3::new(-yaw.sin(), 0.0, -yaw.cos()) * pitch.signum()
        } else {
            Vec3::Y
        };
        Camera {
            eye: target + dir * distance,
            target,
            up,
            projection: Projection::Perspective { fov_y },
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

    /// `view` of the box `(min, max)`, orthographic, the box's bounding sphere filling
    /// `1 / margin` of the image's height.
    pub fn standard_view((min, max): (Vec3, Vec3), view: View, margin: f32) -> Camera {
        let (yaw, pitch) = view.angles();
        let radius = ((max - min).length() * 0.5).max(1e-6);
        let camera = Camera::orbit((min + max) * 0.5, 3.0 * radius, yaw, pitch, 1.0);
        Camera {
            projection: Projection::Orthographic {
                height: 2.0 * radius * margin,
            },
            ..camera
        }
    }

    /// The same view orthographic, showing at the target's distance what the perspective showed
    /// there (a perspective camera's `fov_y`); an orthographic camera is returned as it is.
    pub fn orthographic(self) -> Camera {
        match self.projection {
            Projection::Perspective { fov_y } => Camera {
                projection: Projection::Orthographic {
                    height: 2.0 * self.eye.distance(self.target) * (0.5 * fov_y).tan(),
                },
                ..self
            },
            Projection::Orthographic { .. } => self,
        }
    }

    pub fn is_orthographic(&self) -> bool {
        matches!(self.projection, Projection::Orthographic { .. })
    }

    /// The view-space depth of a depth-buffer value `d` (0 at the near plane, 1 at the far).
    pub fn linear_depth(&self, d: f32) -> f32 {
        let (near, far) = (self.near, self.far);
        match self.projection {
            Projection::Perspective { .. } => near * far / (far - d * (far - near)),
            Projection::Orthographic { .. } => near + d * (far - near),
        }
    }

    /// View units one pixel spans, vertically, at view depth `depth` in an image `height`
    /// pixels high (the same at every depth in an orthographic view).
    pub fn pixel_span(&self, depth: f32, height: u32) -> f32 {
        let height = height.max(1) as f32;
        match self.projection {
            Projection::Perspective { fov_y } => 2.0 * (0.5 * fov_y).tan() * depth / height,
            Projection::Orthographic { height: world } => world / height,
        }
    }

    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye, self.target, self.up)
    }

    pub fn projection(&self, aspect: f32) -> Mat4 {
        let aspect = aspect.max(1e-6);
        match self.projection {
            Projection::Perspective { fov_y } => {
                Mat4::perspective_rh(fov_y, aspect, self.near, self.far)
            }
            Projection::Orthographic { height } => {
                let (h, w) = (0.5 * height, 0.5 * height * aspect);
                Mat4::orthographic_rh(-w, w, -h, h, self.near, self.far)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_views_look_along_the_axes() {
        let bounds = (Vec3::splat(-1.0), Vec3::splat(1.0));
        let towards = |view| {
            let c = Camera::standard_view(bounds, view, 1.1);
            (c.eye - c.target).normalize()
        };
        let close = |a: Vec3, b: Vec3| a.distance(b) < 1e-5;
        assert!(close(towards(View::Front), Vec3::Z));
        assert!(close(towards(View::Back), -Vec3::Z));
        assert!(close(towards(View::Right), Vec3::X));
        assert!(close(towards(View::Left), -Vec3::X));
        assert!(close(towards(View::Top), Vec3::Y));
        assert!(close(towards(View::Bottom), -Vec3::Y));
        assert!(close(towards(View::Isometric), Vec3::ONE.normalize()));
        // Straight down, the model's back is at the top of the image.
        let top = Camera::standard_view(bounds, View::Top, 1.1);
        let up_on_screen = top.view().transform_vector3(-Vec3::Z);
        assert!(up_on_screen.y > 0.99, "{up_on_screen}");
        assert!(top.view().is_finite());
        for view in View::ALL {
            assert_eq!(View::from_name(view.name()), Some(view));
        }
    }

    #[test]
    fn an_orthographic_camera_keeps_what_the_perspective_showed_at_the_target() {
        let c = Camera::orbit(Vec3::ZERO, 10.0, 0.3, 0.2, 0.5);
        let o = c.orthographic();
        let Projection::Orthographic { height } = o.projection else {
            panic!("not orthographic");
        };
        assert!((height - 20.0 * 0.25f32.tan()).abs() < 1e-5);
        // A point at the target's depth lands on the same pixel in both.
        let p = c.target
            + c.view()
                .inverse()
                .transform_vector3(Vec3::new(1.0, 0.5, 0.0));
        let at = |cam: &Camera| (cam.projection(1.5) * cam.view()).project_point3(p);
        assert!(at(&c).truncate().distance(at(&o).truncate()) < 1e-4);
    }

    #[test]
    fn depth_and_pixel_span_agree_with_the_projection_matrix() {
        let c = Camera::orbit(Vec3::ZERO, 10.0, 0.3, 0.2, 0.5);
        for camera in [c, c.orthographic()] {
            let projection = camera.projection(1.5);
            let at_unit = 2.0 / (projection.y_axis.y * 480.0);
            let expected = if camera.is_orthographic() {
                at_unit
            } else {
                7.0 * at_unit
            };
            assert!((camera.pixel_span(7.0, 480) - expected).abs() < 1e-6 * expected);
            // A point 7 units in front of the eye: its depth-buffer value maps back to 7.
            let d = projection.project_point3(Vec3::new(0.0, 0.0, -7.0)).z;
            assert!(
                (camera.linear_depth(d) - 7.0).abs() < 1e-3,
                "{}",
                camera.linear_depth(d)
            );
        }
    }
}
