//! The part of the frame a scene can draw on: the screen rectangle of its models' bounding
//! boxes. The screen-space passes are scissored to it, since on a software rasteriser every pixel
//! a pass shades costs the same, paper or model, and a viewer shows a model with paper around it.

use glam::{Mat4, Vec3, Vec4Swizzles};

/// Whole pixels of the frame: columns `x..x + width`, rows `y..y + height` (y down).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl PixelRect {
    pub fn full((width, height): (u32, u32)) -> PixelRect {
        PixelRect {
            x: 0,
            y: 0,
            width,
            height,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.width == 0 || self.height == 0
    }

    /// This rectangle on a frame `factor` times smaller, grown to whole pixels, plus `margin`
    /// pixels, within `size` (the smaller frame's).
    pub fn scaled_down(&self, factor: u32, margin: u32, size: (u32, u32)) -> PixelRect {
        if self.is_empty() {
            return *self;
        }
        let x0 = (self.x / factor).saturating_sub(margin);
        let y0 = (self.y / factor).saturating_sub(margin);
        let x1 = ((self.x + self.width).div_ceil(factor) + margin).min(size.0);
        let y1 = ((self.y + self.height).div_ceil(factor) + margin).min(size.1);
        PixelRect {
            x: x0,
            y: y0,
            width: x1.saturating_sub(x0),
            height: y1.saturating_sub(y0),
        }
    }

    pub fn set_scissor(&self, pass: &mut wgpu::RenderPass) {
        pass.set_scissor_rect(self.x, self.y, self.width, self.height);
    }
}

/// The eight corners of the axis-aligned box `lo`..`hi`.
pub(crate) fn box_corners(lo: Vec3, hi: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// Whether any of the box `lo`..`hi` may lie in the view of `to_clip` (mesh space to clip
/// space): false only when all eight corners lie beyond one plane of the view volume (wgpu's
/// depth range 0..1), which culls the parts of an assembly outside the frame.
pub(crate) fn box_in_view(to_clip: Mat4, (lo, hi): (Vec3, Vec3)) -> bool {
    let corners = box_corners(lo, hi).map(|c| to_clip * c.extend(1.0));
    let beyond = |outside: fn(glam::Vec4) -> bool| corners.iter().all(|&c| outside(c));
    !(beyond(|c| c.x < -c.w)
        || beyond(|c| c.x > c.w)
        || beyond(|c| c.y < -c.w)
        || beyond(|c| c.y > c.w)
        || beyond(|c| c.z < 0.0)
        || beyond(|c| c.z > c.w))
}

/// The pixels that the boxes (model-space bounds, each with its model-to-world transform) cover
/// on a `size` frame under `view_projection`, grown by `margin` pixels. A box that reaches behind
/// the camera could cover anything: then the whole frame.
pub fn covered_rect(
    view_projection: Mat4,
    boxes: impl IntoIterator<Item = ((Vec3, Vec3), Mat4)>,
    size: (u32, u32),
    margin: f32,
) -> PixelRect {
    let (w, h) = (size.0 as f32, size.1 as f32);
    let (mut lo, mut hi) = (
        glam::Vec2::splat(f32::INFINITY),
        glam::Vec2::splat(f32::NEG_INFINITY),
    );
    for ((min, max), transform) in boxes {
        let to_clip = view_projection * transform;
        for corner in box_corners(min, max) {
            let clip = to_clip * corner.extend(1.0);
            if clip.w <= 1e-6 {
                return PixelRect::full(size);
            }
            let ndc = clip.xy() / clip.w;
            let pixel = glam::Vec2::new((ndc.x * 0.5 + 0.5) * w, (0.5 - ndc.y * 0.5) * h);
            lo = lo.min(pixel);
            hi = hi.max(pixel);
        }
    }
    if lo.x > hi.x {
        return PixelRect {
            x: 0,
            y: 0,
            width: 0,
            height: 0,
        };
    }
    let x0 = (lo.x - margin).floor().clamp(0.0, w);
    let y0 = (lo.y - margin).floor().clamp(0.0, h);
    let x1 = (hi.x + margin).ceil().clamp(0.0, w);
    let y1 = (hi.y + margin).ceil().clamp(0.0, h);
    PixelRect {
        x: x0 as u32,
        y: y0 as u32,
        width: (x1 - x0).max(0.0) as u32,
        height: (y1 - y0).max(0.0) as u32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Mat4 {
        let view = Mat4::look_at_rh(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y);
        Mat4::perspective_rh(45f32.to_radians(), 2.0, 0.1, 100.0) * view
    }

    #[test]
    fn a_centred_box_covers_a_centred_rectangle_with_its_margin() {
        let unit = ((Vec3::splat(-0.5), Vec3::splat(0.5)), Mat4::IDENTITY);
        let r = covered_rect(camera(), [unit], (200, 100), 3.0);
        // Symmetric about the centre, inside the frame, larger than the margin alone.
        assert_eq!(r.x, 200 - (r.x + r.width));
        assert_eq!(r.y, 100 - (r.y + r.height));
        assert!(
            r.width > 6 && r.width < 200 && r.height > 6 && r.height < 100,
            "{r:?}"
        );
        // Moving the box right moves the rectangle right.
        let moved = (
            (Vec3::splat(-0.5), Vec3::splat(0.5)),
            Mat4::from_translation(Vec3::X),
        );
        assert!(covered_rect(camera(), [moved], (200, 100), 3.0).x > r.x);
    }

    #[test]
    fn behind_the_camera_is_everything_and_nothing_is_nothing() {
        let around = ((Vec3::splat(-10.0), Vec3::splat(10.0)), Mat4::IDENTITY);
        assert_eq!(
            covered_rect(camera(), [around], (200, 100), 0.0),
            PixelRect::full((200, 100))
        );
        assert!(covered_rect(camera(), [], (200, 100), 0.0).is_empty());
        // Off to the side, out of view: clipped to nothing.
        let aside = (
            (Vec3::splat(-0.5), Vec3::splat(0.5)),
            Mat4::from_translation(Vec3::X * 50.0),
        );
        assert!(covered_rect(camera(), [aside], (200, 100), 2.0).is_empty());
    }

    #[test]
    fn scaling_down_grows_to_whole_pixels() {
        let r = PixelRect {
            x: 3,
            y: 5,
            width: 10,
            height: 4,
        };
        let half = r.scaled_down(2, 1, (100, 100));
        assert_eq!(
            half,
            PixelRect {
                x: 0,
                y: 1,
                width: 8,
                height: 5
            }
        );
    }
}
