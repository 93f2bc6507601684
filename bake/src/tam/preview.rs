//! A contact sheet of the TAM and the paper for a person to look at: one row per tone, its mip
//! levels side by side at their own size; then the paper albedo and its relief, lit from the
//! upper left.

use super::{Paper, Tam};
use image::{GrayImage, Luma};

const GAP: u32 = 8;

pub fn contact_sheet(tam: &Tam, paper: &Paper) -> GrayImage {
    let t = &tam.texture;
    let levels = t.levels.len() as u32;
    let row_width: u32 = (0..levels)
        .map(|m| (t.width >> m).max(1) + GAP)
        .sum::<u32>()
        + GAP;
    let paper_size = paper.albedo.width;
    let width = row_width.max(2 * paper_size + 3 * GAP);
    let height = t.layers * (t.height + GAP) + GAP + paper_size + GAP;
    let mut sheet = GrayImage::from_pixel(width, height, Luma([128]));
    for layer in 0..t.layers {
        let mut x = GAP;
        let y = GAP + layer * (t.height + GAP);
        for m in 0..levels {
            let size = (t.width >> m).max(1);
            let data = t.layer(m, layer);
            for py in 0..size {
                for px in 0..size {
                    sheet.put_pixel(x + px, y + py, Luma([data[(py * size + px) as usize]]));
                }
            }
            x += size + GAP;
        }
    }
    let y = GAP + t.layers * (t.height + GAP);
    let albedo = paper.albedo.layer(0, 0);
    let relief = paper.relief.layer(0, 0);
    let light = glam::Vec3::new(-0.5, -0.5, 0.7).normalize();
    for py in 0..paper_size {
        for px in 0..paper_size {
            let i = ((py * paper_size + px) * 4) as usize;
            let grey = 0.299 * albedo[i] as f32
                + 0.587 * albedo[i + 1] as f32
                + 0.114 * albedo[i + 2] as f32;
            sheet.put_pixel(GAP + px, y + py, Luma([grey as u8]));
            let n = glam::Vec3::new(relief[i] as f32, relief[i + 1] as f32, relief[i + 2] as f32)
                / 127.5
                - 1.0;
            let lit = (n.normalize_or_zero().dot(light).max(0.0) * 255.0) as u8;
            sheet.put_pixel(2 * GAP + paper_size + px, y + py, Luma([lit]));
        }
    }
    sheet
}
