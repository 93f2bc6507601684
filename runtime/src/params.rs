//! Every render parameter in one serde struct with documented defaults: the viewer's parameter
//! file and hot reload set it, hosts set it with `SketchRenderer::set_params`.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderParams {
    /// Direction towards the light, in world space (normalised on use). The tone is the diffuse
    /// term n·l (thesis 3.3).
    pub light_direction: [f32; 3],
    /// Diffuse light that reaches surfaces facing away from the light, 0..1.
    pub ambient: f32,
    /// Size on screen, in pixels, of one tile of the tonal art map: larger draws longer strokes
    /// (their width and spacing on screen are the TAM's own). With `stroke_space = "surface"` it
    /// is at most half the TAM's size (`sketch-bake`'s `tam.size`), so that no stroke is drawn
    /// magnified.
    pub stroke_scale: f32,
    /// Where the TAM is mapped: "surface" glues the strokes to the model, at a constant size on
    /// screen whatever the distance; "screen" is the thesis's mapping, turned about each cell's
    /// projected centre, where strokes slide over the model as the camera moves.
    pub stroke_space: StrokeSpace,
    /// Strokes are continuous over patches of the model this big (a fraction of each mesh's
    /// bounding-box diagonal, and never shorter than its longest edge): larger gives longer
    /// unbroken strokes, smaller lets them turn more tightly with the curvature directions
    /// without moiré.
    pub stroke_coherence: f32,
    /// Brightness operator of thesis 2.4.1, y = x^exponent applied to the stroke image:
    /// 0.5 is the thesis's square root, 1 leaves the strokes as drawn.
    pub contrast_exponent: f32,
    /// Paper effect of thesis 2.4.2: how much darker a stroke gets where it runs against the
    /// slope of the paper's height map (0 = off).
    pub paper_strength: f32,
    /// Size on screen, in pixels, of one tile of the paper texture.
    pub paper_scale: f32,
    /// Contours: half-width of the detected lines in pixels (the same at every camera distance).
    pub contour_width: f32,
    /// Contours: a depth discontinuity is an edge where the depth leaves the plane of its
    /// neighbours by more than this fraction of the depth itself (scale-free).
    pub contour_depth_threshold: f32,
    /// Contours: a crease is an edge where the normal turns by more than this across the line
    /// (Sobel magnitude of the unit normal; about the sine of the crease angle).
    pub contour_normal_threshold: f32,
    /// Contours: darkness of the outline, 0 (none) to 1.
    pub contour_darkness: f32,
    /// Contours: the outline is drawn three times, each copy displaced by a sine wave of this
    /// amplitude in pixels (thesis 3.2), so it reads as overlapping pencil lines.
    pub contour_wobble: f32,
    /// Lines and contours drawn finer with distance, so that the far parts of an assembly do not
    /// drown in their outlines (Pencil+ 4's "reduction").
    pub width_by_distance: WidthByDistance,
    /// Ambient occlusion: how much it darkens the tone (0 = off, 1 = fully).
    pub occlusion_strength: f32,
    /// Ambient occlusion: radius of the sampling kernel, as a fraction of the scene's
    /// bounding-box diagonal.
    pub occlusion_radius: f32,
    /// Ambient occlusion kernel: "hemisphere" around the normal, or Crytek's "sphere".
    pub occlusion_kernel: OcclusionKernel,
    /// What the composite shows: the "final" sketch, or one intermediate image alone
    /// ("contours", "strokes", "occlusion", "tone") for tuning.
    pub show: Show,
    /// The feature lines baked with the asset (creases, open borders, borders between parts),
    /// drawn with the contours' graphite: each role on or off, with its width and darkness.
    pub lines: LineParams,
    /// What the marks and the paper are coloured: graphite on white paper by default; each
    /// part's material (coloured pencil); light chalk on a dark ground (blueprint).
    pub colour: ColourParams,
}

/// The colours of a drawing (`RenderParams::colour`). Colours are linear RGB, 0..1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ColourParams {
    /// Colour the interior strokes by each part's glTF material (`baseColorFactor` × its base
    /// colour texture × `COLOR_0`): coloured pencil. The pigment glazes the paper (a
    /// multiplicative, Beer–Lambert mix: darker strokes are thicker layers, so more saturated),
    /// and the tone follows the light times the material's luminance, so a dark part is
    /// hatched densely and a light one lightly. A part without a material is white: graphite.
    pub materials: bool,
    /// With `materials`: how much the contours and feature lines take a shade of their part's
    /// colour, 0 (graphite) to 1.
    pub contour_tint: f32,
    /// The colour of every mark where `materials` is off: black is graphite; a light colour on
    /// a dark `paper` draws the inverted, blueprint drawing (marks lighter than the ground).
    pub lead: [f32; 3],
    /// The paper's colour; absent, the baked paper's own albedo (every style shares the baked
    /// paper's relief).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper: Option<[f32; 3]>,
    /// With `paper`: how much the baked paper's height shades its colour, 0 (flat) to 1.
    pub paper_grain: f32,
}

impl Default for ColourParams {
    fn default() -> Self {
        ColourParams {
            materials: false,
            contour_tint: 0.0,
            lead: [0.0; 3],
            paper: None,
            paper_grain: 0.3,
        }
    }
}

impl ColourParams {
    fn validate(&self) -> Result<(), String> {
        let unit = |c: &[f32; 3]| c.iter().all(|v| (0.0..=1.0).contains(v));
        if !unit(&self.lead) || !self.paper.as_ref().is_none_or(unit) {
            return Err("colour.lead and colour.paper must be RGB in 0..=1".to_owned());
        }
        if !(0.0..=1.0).contains(&self.contour_tint) || !(0.0..=1.0).contains(&self.paper_grain) {
            return Err("colour.contour_tint and colour.paper_grain must lie in 0..=1".to_owned());
        }
        Ok(())
    }
}

/// How the baked feature lines are drawn (formats/SPEC.md 3.4). Off by default in the sketch
/// look, whose image-space contours already draw silhouettes and creases; a technical drawing
/// turns them on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineParams {
    pub crease: LineStyle,
    pub boundary: LineStyle,
    pub part: LineStyle,
    /// Also draw the lines of the shown roles where a surface hides them, dashed.
    pub hidden: bool,
    /// Hidden lines: their width as a fraction of their role's (technical drawing's "half
    /// weight").
    pub hidden_weight: f32,
    /// Hidden lines: one dash and one gap, in pixels. The dashes are fixed to the edge: they
    /// keep their place on it as the view turns, at a length measured at the part's distance.
    pub dash_period: f32,
    /// Pixels over which a line darkens from its start, as the pencil lands, and fades before
    /// its end, as it lifts (twice as long); closed loops run on. 0 draws every line at full
    /// pressure.
    pub taper: f32,
    /// How much of the graphite's streaks show along a line, 0 (a flat band) to 1: lighter and
    /// darker runs a few pixels long, fixed to the edge like the dashes, and a line lighter at
    /// its sides than along its middle.
    pub grain: f32,
}

/// One role's line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineStyle {
    pub visible: bool,
    /// Pixels, the same at every distance.
    pub width: f32,
    /// 0 (none) to 1, before `contour_darkness`, which darkens every line.
    pub darkness: f32,
}

impl Default for LineStyle {
    fn default() -> Self {
        LineStyle {
            visible: false,
            width: 2.0,
            darkness: 1.0,
        }
    }
}

impl Default for LineParams {
    fn default() -> Self {
        LineParams {
            crease: LineStyle::default(),
            boundary: LineStyle::default(),
            part: LineStyle::default(),
            hidden: false,
            hidden_weight: 0.5,
            dash_period: 12.0,
            taper: 6.0,
            grain: 0.35,
        }
    }
}

impl LineParams {
    /// Every role shown, hidden lines dashed: the technical-drawing set.
    pub fn technical() -> LineParams {
        let shown = LineStyle {
            visible: true,
            ..LineStyle::default()
        };
        LineParams {
            crease: shown,
            boundary: shown,
            part: shown,
            hidden: true,
            ..LineParams::default()
        }
    }

    /// The style of `role`.
    pub fn style(&self, role: sketch_formats::LineRole) -> &LineStyle {
        match role {
            sketch_formats::LineRole::Crease => &self.crease,
            sketch_formats::LineRole::Boundary => &self.boundary,
            sketch_formats::LineRole::Part => &self.part,
        }
    }

    /// Whether any line is drawn at all.
    pub fn any_visible(&self) -> bool {
        sketch_formats::LineRole::ALL
            .iter()
            .any(|&r| self.style(r).visible && self.style(r).darkness > 0.0)
    }

    fn validate(&self) -> Result<(), String> {
        for role in sketch_formats::LineRole::ALL {
            let style = self.style(role);
            let name = role.name();
            if !(style.width >= 0.5 && style.width <= 16.0) {
                return Err(format!("lines.{name}.width must lie in 0.5..=16 pixels"));
            }
            if !(0.0..=1.0).contains(&style.darkness) {
                return Err(format!("lines.{name}.darkness must lie in 0..=1"));
            }
        }
        if !(self.hidden_weight > 0.0 && self.hidden_weight <= 1.0) {
            return Err("lines.hidden_weight must lie in (0, 1]".to_owned());
        }
        if !(self.dash_period >= 2.0 && self.dash_period <= 1000.0) {
            return Err("lines.dash_period must lie in 2..=1000 pixels".to_owned());
        }
        if !(0.0..=1.0).contains(&self.grain) {
            return Err("lines.grain must lie in 0..=1".to_owned());
        }
        if !(0.0..=1000.0).contains(&self.taper) {
            return Err("lines.taper must lie in 0..=1000 pixels".to_owned());
        }
        Ok(())
    }
}

/// How the width of lines and contours falls off with the distance from the eye, as multiples
/// of the view distance (the eye's distance to the point it looks at): full width up to `from`,
/// easing (smoothstep) to `scale` times it at `to` and beyond. Feature lines get thinner;
/// contours, whose width is their detector's reach, get lighter by as much. `scale = 1` (the
/// default) keeps every line at its width.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WidthByDistance {
    pub from: f32,
    pub to: f32,
    pub scale: f32,
}

impl Default for WidthByDistance {
    fn default() -> Self {
        WidthByDistance {
            from: 1.0,
            to: 3.0,
            scale: 1.0,
        }
    }
}

impl WidthByDistance {
    /// The width's factor at `distance` view distances.
    pub fn at(&self, distance: f32) -> f32 {
        let t = ((distance - self.from) / (self.to - self.from)).clamp(0.0, 1.0);
        1.0 + (self.scale - 1.0) * t * t * (3.0 - 2.0 * t)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Show {
    #[default]
    Final,
    Contours,
    Strokes,
    Occlusion,
    Tone,
}

impl Show {
    /// The code composite.wgsl switches on.
    pub(crate) fn code(self) -> u32 {
        match self {
            Show::Final => 0,
            Show::Contours => 1,
            Show::Strokes => 2,
            Show::Occlusion => 3,
            Show::Tone => 4,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StrokeSpace {
    /// Coordinates in each cell's tangent plane on the model, in two blended octaves.
    #[default]
    Surface,
    /// Screen coordinates about each cell's projected centre (thesis 2.2.3).
    Screen,
}

impl StrokeSpace {
    /// The code interior.wgsl switches on.
    pub(crate) fn code(self) -> u32 {
        match self {
            StrokeSpace::Surface => 0,
            StrokeSpace::Screen => 1,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OcclusionKernel {
    /// Normal-oriented hemisphere: flat surfaces stay unoccluded.
    Hemisphere,
    /// Crytek's sphere (2007), for comparison: flat surfaces come out half occluded.
    Sphere,
}

impl Default for RenderParams {
    fn default() -> Self {
        RenderParams {
            light_direction: [-0.5, 0.8, 0.6],
            ambient: 0.0,
            stroke_scale: 256.0,
            stroke_space: StrokeSpace::Surface,
            stroke_coherence: 0.07,
            contrast_exponent: 0.5,
            paper_strength: 0.6,
            paper_scale: 512.0,
            contour_width: 1.0,
            contour_depth_threshold: 0.02,
            contour_normal_threshold: 0.6,
            contour_darkness: 0.85,
            contour_wobble: 1.2,
            width_by_distance: WidthByDistance::default(),
            occlusion_strength: 0.8,
            occlusion_radius: 0.08,
            occlusion_kernel: OcclusionKernel::Hemisphere,
            show: Show::Final,
            lines: LineParams::default(),
            colour: ColourParams::default(),
        }
    }
}

impl RenderParams {
    /// Reads a parameter file (TOML, the fields of this struct; missing ones keep their
    /// defaults) and validates it; errors name the file.
    #[cfg(feature = "params-file")]
    pub fn from_file(path: &std::path::Path) -> Result<RenderParams, crate::RuntimeError> {
        let fail = |message: String| crate::RuntimeError::Asset {
            path: path.to_owned(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
        let params: RenderParams = toml::from_str(&text).map_err(|e| fail(e.to_string()))?;
        params.validate().map_err(fail)?;
        Ok(params)
    }

    /// Refuses values the shaders cannot use, naming the parameter.
    pub fn validate(&self) -> Result<(), String> {
        let finite = self.light_direction.iter().all(|c| c.is_finite());
        if !finite || self.light_direction.iter().all(|&c| c == 0.0) {
            return Err("light_direction must be a finite, non-zero vector".to_owned());
        }
        if !(0.0..=1.0).contains(&self.ambient) {
            return Err("ambient must lie in 0..=1".to_owned());
        }
        for (name, value) in [
            ("stroke_scale", self.stroke_scale),
            ("paper_scale", self.paper_scale),
            ("contrast_exponent", self.contrast_exponent),
            ("stroke_coherence", self.stroke_coherence),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(format!("{name} must be > 0"));
            }
        }
        if !(self.contour_width >= 0.5 && self.contour_width <= 8.0) {
            return Err("contour_width must lie in 0.5..=8 pixels".to_owned());
        }
        for (name, value) in [
            ("contour_depth_threshold", self.contour_depth_threshold),
            ("contour_normal_threshold", self.contour_normal_threshold),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(format!("{name} must be > 0"));
            }
        }
        if !(0.0..=1.0).contains(&self.contour_darkness)
            || !(0.0..=8.0).contains(&self.contour_wobble)
        {
            return Err(
                "contour_darkness must lie in 0..=1 and contour_wobble in 0..=8".to_owned(),
            );
        }
        let radius_ok = self.occlusion_radius > 0.0 && self.occlusion_radius <= 1.0;
        if !((0.0..=1.0).contains(&self.occlusion_strength) && radius_ok) {
            return Err(
                "occlusion_strength must lie in 0..=1 and occlusion_radius in (0, 1]".to_owned(),
            );
        }
        if !(0.0..=4.0).contains(&self.paper_strength) {
            return Err("paper_strength must lie in 0..=4".to_owned());
        }
        let w = &self.width_by_distance;
        if !(w.from >= 0.0 && w.to > w.from && w.to.is_finite() && w.scale > 0.0 && w.scale <= 1.0)
        {
            return Err("width_by_distance needs 0 <= from < to and scale in (0, 1]".to_owned());
        }
        self.colour.validate()?;
        self.lines.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert_eq!(RenderParams::default().validate(), Ok(()));
        let bad = RenderParams {
            stroke_scale: 0.0,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().contains("stroke_scale"));
        let dark = RenderParams {
            light_direction: [0.0; 3],
            ..Default::default()
        };
        assert!(dark.validate().unwrap_err().contains("light_direction"));
    }

    #[test]
    fn a_parameter_file_sets_the_lines_by_role() {
        let text = "[lines]\nhidden = true\n[lines.crease]\nvisible = true\nwidth = 3.0\n";
        let params: RenderParams = toml::from_str(text).unwrap();
        assert!(params.lines.crease.visible && params.lines.hidden);
        assert_eq!(params.lines.crease.width, 3.0);
        assert!(!params.lines.part.visible);
        assert!(params.lines.any_visible());
        assert!(!RenderParams::default().lines.any_visible());
        let mut thick = RenderParams::default();
        thick.lines.part.width = 40.0;
        assert!(thick.validate().unwrap_err().contains("lines.part.width"));
    }

    #[test]
    fn a_parameter_file_names_the_stroke_space() {
        let screen: RenderParams = toml::from_str("stroke_space = \"screen\"\n").unwrap();
        assert_eq!(screen.stroke_space, StrokeSpace::Screen);
        let default: RenderParams = toml::from_str("").unwrap();
        assert_eq!(default.stroke_space, StrokeSpace::Surface);
        let wrong = toml::from_str::<RenderParams>("stroke_space = \"object\"\n").unwrap_err();
        assert!(wrong.to_string().contains("surface"), "{wrong}");
    }
}
