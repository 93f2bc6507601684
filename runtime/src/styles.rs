//! Drawing styles: named starting points of the render parameters (with the paper's colour),
//! for `sketch-render --style`, the viewer's style key and hosts. A parameter file written from
//! one (`sketch-render --print-style NAME`) holds every value, so it can be tuned from there.

use crate::params::{ColourParams, LineParams, RenderParams};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrawingStyle {
    /// Graphite on white paper (thesis 2.1–2.5): the default parameters.
    Graphite,
    /// Each part's material colour as coloured pencil, contours a dark shade of it.
    ColouredPencil,
    /// White chalk lines and hatching on a Prussian-blue ground: the graphite drawing inverted,
    /// as the blueprint process printed a pencil drawing (its marks come out light), not a
    /// colour filter over it.
    Blueprint,
    /// Every baked feature line, hidden ones dashed, over light hatching, in an orthographic
    /// view.
    Technical,
}

impl DrawingStyle {
    pub const ALL: [DrawingStyle; 4] = [
        DrawingStyle::Graphite,
        DrawingStyle::ColouredPencil,
        DrawingStyle::Blueprint,
        DrawingStyle::Technical,
    ];

    pub fn name(self) -> &'static str {
        match self {
            DrawingStyle::Graphite => "graphite",
            DrawingStyle::ColouredPencil => "coloured-pencil",
            DrawingStyle::Blueprint => "blueprint",
            DrawingStyle::Technical => "technical",
        }
    }

    pub fn from_name(name: &str) -> Option<DrawingStyle> {
        DrawingStyle::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The next style, for a viewer's key that cycles through them.
    pub fn next(self) -> DrawingStyle {
        let i = DrawingStyle::ALL
            .iter()
            .position(|&s| s == self)
            .unwrap_or(0);
        DrawingStyle::ALL[(i + 1) % DrawingStyle::ALL.len()]
    }

    /// Whether the style is meant to be seen in an orthographic view (a camera setting, not a
    /// render parameter: the host or the tool applies it).
    pub fn orthographic(self) -> bool {
        self == DrawingStyle::Technical
    }

    /// The style's render parameters.
    pub fn params(self) -> RenderParams {
        let graphite = RenderParams::default();
        match self {
            DrawingStyle::Graphite => graphite,
            DrawingStyle::ColouredPencil => RenderParams {
                colour: ColourParams {
                    materials: true,
                    contour_tint: 0.6,
                    ..ColourParams::default()
                },
                ..graphite
            },
            DrawingStyle::Blueprint => RenderParams {
                // Lighter hatching: on the dark ground every stroke reads as a highlight, and
                // the drawing should stay mostly ground, as a blueprint is.
                ambient: 0.45,
                contrast_exponent: 0.35,
                contour_darkness: 1.0,
                colour: ColourParams {
                    lead: [0.85, 0.92, 1.0],
                    // Prussian blue, sRGB (0, 49, 83).
                    paper: Some([0.0, 0.0307, 0.0865]),
                    paper_grain: 0.35,
                    ..ColourParams::default()
                },
                ..graphite
            },
            DrawingStyle::Technical => {
                // Finer lines than the sketch's and little shading, so that the lines carry
                // the drawing.
                let mut lines = LineParams::technical();
                for role in [&mut lines.crease, &mut lines.boundary, &mut lines.part] {
                    role.width = 1.5;
                }
                RenderParams {
                    ambient: 0.8,
                    occlusion_strength: 0.15,
                    lines,
                    ..graphite
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_style_is_valid_named_and_cycled_and_graphite_is_the_default() {
        for style in DrawingStyle::ALL {
            assert_eq!(style.params().validate(), Ok(()), "{}", style.name());
            assert_eq!(DrawingStyle::from_name(style.name()), Some(style));
        }
        assert_eq!(DrawingStyle::Graphite.params(), RenderParams::default());
        let mut style = DrawingStyle::Graphite;
        let mut seen = Vec::new();
        for _ in 0..4 {
            seen.push(style);
            style = style.next();
        }
        assert_eq!(style, DrawingStyle::Graphite);
        assert_eq!(seen, DrawingStyle::ALL);
        assert_eq!(DrawingStyle::from_name("sepia"), None);
    }

    #[test]
    fn a_printed_style_reads_back_as_itself() {
        for style in DrawingStyle::ALL {
            let text = toml::to_string(&style.params()).unwrap();
            let back: RenderParams = toml::from_str(&text).unwrap();
            assert_eq!(back, style.params(), "{}", style.name());
        }
    }
}
