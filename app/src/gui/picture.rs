//! "Save PNG" of the current plot or of the 3D view: a screenshot of the window, cropped to
//! the region on screen, encoded as PNG and handed to the file host (native: a path;
//! browser: a download).

use eframe::egui;
use std::sync::{Arc, Mutex};

/// A picture asked for and not yet saved.
#[derive(Debug)]
struct PictureJob {
    /// The region, in points.
    region: egui::Rect,
    /// Suggested file name.
    name: String,
    requested: bool,
    /// Frames waited for the screenshot (a backend without screenshots never answers).
    waited: u32,
    image: ImageSlot,
}

/// `image` cropped to `region` (points, at `pixels_per_point`), as PNG bytes; an error for
/// an empty region.
pub fn crop_png(image: &egui::ColorImage, region: egui::Rect, pixels_per_point: f32) -> Result<Vec<u8>, String> {
    let [w, h] = image.size;
    let px = |x: f32, n: usize| ((x * pixels_per_point).round().max(0.0) as usize).min(n);
    let (x0, x1) = (px(region.left(), w), px(region.right(), w));
    let (y0, y1) = (px(region.top(), h), px(region.bottom(), h));
    if x1 <= x0 || y1 <= y0 {
        return Err(format!("nothing to save: the region {region:?} is outside the {w}×{h} window"));
    }
    let mut rgba = Vec::with_capacity((x1 - x0) * (y1 - y0) * 4);
    for y in y0..y1 {
        for c in &image.pixels[y * w + x0..y * w + x1] {
            rgba.extend_from_slice(&c.to_array());
        }
    }
    let mut png = Vec::new();
    image::write_buffer_with_format(
        &mut std::io::Cursor::new(&mut png),
        &rgba,
        (x1 - x0) as u32,
        (y1 - y0) as u32,
        image::ExtendedColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .map_err(|e| format!("cannot encode the PNG: {e}"))?;
    Ok(png)
}

/// Where a requested window screenshot arrives.
pub type ImageSlot = Arc<Mutex<Option<Arc<egui::ColorImage>>>>;

/// Asks eframe for a screenshot of the window; it arrives in `slot` some frames later (a
/// repaint is requested then). Used by "Save PNG" and the smoke tests' screenshot switch.
pub fn request_screenshot_into(ctx: &egui::Context, slot: &ImageSlot) {
    let slot = slot.clone();
    let repaint = ctx.clone();
    ctx.request_screenshot(move |img| {
        if let Ok(mut s) = slot.lock() {
            *s = Some(img);
        }
        repaint.request_repaint();
    });
}

/// "Save PNG" in progress: at most one picture at a time.
#[derive(Debug, Default)]
pub struct Pictures {
    job: Option<PictureJob>,
}

/// A picture ready to save, or why there is none.
pub type Picture = Result<(String, Vec<u8>), String>;

impl Pictures {
    /// Asks for a PNG of `region` (points) at the next frames, saved as `name`.
    pub fn save(&mut self, region: egui::Rect, name: String) {
        self.job = Some(PictureJob { region, name, requested: false, waited: 0, image: Arc::default() });
    }

    /// Drives the picture asked for: requests the screenshot, then crops and encodes it;
    /// the PNG (with its name) once it is ready, or why it could not be made.
    pub fn drive(&mut self, ctx: &egui::Context) -> Option<Picture> {
        let job = self.job.as_mut()?;
        ctx.request_repaint();
        if !job.requested {
            job.requested = true;
            request_screenshot_into(ctx, &job.image);
            return None;
        }
        let img = job.image.lock().ok().and_then(|mut s| s.take());
        match img {
            Some(img) => {
                let result = crop_png(&img, job.region, ctx.pixels_per_point());
                let name = job.name.clone();
                self.job = None;
                Some(result.map(|bytes| (name, bytes)))
            }
            None => {
                job.waited += 1;
                if job.waited > 120 {
                    self.job = None;
                    return Some(Err("this renderer gave no screenshot to save".into()));
                }
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The crop keeps exactly the region's pixels, at the window's pixel density.
    #[test]
    fn the_crop_keeps_the_region_at_its_pixel_density() {
        let (w, h) = (40, 30);
        let pixels = (0..w * h).map(|i| egui::Color32::from_rgb((i % w) as u8, (i / w) as u8, 7)).collect::<Vec<_>>();
        let img = egui::ColorImage::new([w, h], pixels);
        let region = egui::Rect::from_min_max(egui::pos2(5.0, 4.0), egui::pos2(15.0, 10.0));
        let png = crop_png(&img, region, 2.0).unwrap();
        let back = image::load_from_memory(&png).unwrap().to_rgba8();
        assert_eq!(back.dimensions(), (20, 12));
        // The top-left pixel is the window's (10, 8), the bottom-right (29, 19).
        assert_eq!(back.get_pixel(0, 0).0, [10, 8, 7, 255]);
        assert_eq!(back.get_pixel(19, 11).0, [29, 19, 7, 255]);
        let e = crop_png(&img, egui::Rect::from_min_max(egui::pos2(50.0, 50.0), egui::pos2(60.0, 60.0)), 1.0);
        assert!(e.unwrap_err().contains("outside"));
    }
}
