//! A world's shapes (the ones the HTML replay draws: [`World::backdrop`](super::World::backdrop)
//! under [`World::shapes`](super::World::shapes)) drawn into RGB pixels, for Gymnasium's
//! `render_mode="rgb_array"` and the videos `RecordVideo` makes of it.
//!
//! The picture's extent is fixed by its caller for an episode ([`Extent::of`] the episode's first
//! shapes), so that every frame of an episode has the same size, as a video needs; what lies
//! outside it is cut off. A shape covers the pixels whose centres it covers.

use super::Shape;
use super::ShapeKind;

/// The background, as the HTML replay's.
const BACKGROUND: [u8; 3] = [0xfa, 0xfa, 0xfa];

/// The longest side a picture is drawn at, in pixels, at most (a world unit is a whole number
/// of pixels, from 2 to 32).
const LONGEST: f64 = 512.0;

/// The part of the world's plane a picture shows, in the world's units, and its pixels per unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
    pub scale: u32,
}

impl Extent {
    /// The box round every shape (a unit square at the origin where there are none), at the
    /// largest whole scale that keeps the longest side within 512 pixels.
    pub fn of<'a>(shapes: impl IntoIterator<Item = &'a Shape>) -> Extent {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for s in shapes {
            let (x0, y0, x1, y1) = corners(s);
            b = [b[0].min(x0), b[1].min(y0), b[2].max(x1), b[3].max(y1)];
        }
        if !(b[0] < b[2] && b[1] < b[3]) || b.iter().any(|v| !v.is_finite()) {
            b = [0.0, 0.0, 1.0, 1.0];
        }
        let longest = (b[2] - b[0]).max(b[3] - b[1]);
        let scale = (LONGEST / longest).floor().clamp(2.0, 32.0) as u32;
        Extent {
            x0: b[0],
            y0: b[1],
            x1: b[2],
            y1: b[3],
            scale,
        }
    }

    /// Width and height in pixels: even (as H.264's 4:2:0 video wants), at most 4,096 each
    /// whatever the extent.
    pub fn pixels(&self) -> (usize, usize) {
        let side = |a: f64, b: f64| {
            let n = ((b - a) * self.scale as f64).ceil() as usize;
            (n + n % 2).clamp(2, 4_096)
        };
        (side(self.x0, self.x1), side(self.y0, self.y1))
    }
}

fn corners(s: &Shape) -> (f64, f64, f64, f64) {
    match s.kind {
        ShapeKind::Rect => (s.x, s.y, s.x + s.w, s.y + s.h),
        ShapeKind::Circle => {
            let r = s.w / 2.0;
            (s.x - r, s.y - r, s.x + r, s.y + r)
        }
    }
}

/// A CSS colour as `#rgb` or `#rrggbb`.
pub fn colour(fill: &str) -> Result<[u8; 3], String> {
    let bad = || {
        format!("a shape's fill `{fill}`: pictures take CSS colours written `#rgb` or `#rrggbb`")
    };
    let hex = fill.strip_prefix('#').ok_or_else(bad)?;
    if !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let digit = |i: usize| u8::from_str_radix(&hex[i..i + 1], 16).expect("a hex digit");
    match hex.len() {
        3 => Ok([digit(0) * 17, digit(1) * 17, digit(2) * 17]),
        6 => Ok([
            digit(0) * 16 + digit(1),
            digit(2) * 16 + digit(3),
            digit(4) * 16 + digit(5),
        ]),
        _ => Err(bad()),
    }
}

/// The shapes, in order (later ones over earlier ones), as `height` rows of `width` RGB pixels.
pub fn draw<'a>(
    extent: &Extent,
    shapes: impl IntoIterator<Item = &'a Shape>,
) -> Result<(usize, usize, Vec<u8>), String> {
    let (width, height) = extent.pixels();
    let mut px = BACKGROUND.repeat(width * height);
    let k = extent.scale as f64;
    // Pixel (i, j)'s centre in the world's units.
    let at = |i: usize, j: usize| {
        (
            extent.x0 + (i as f64 + 0.5) / k,
            extent.y0 + (j as f64 + 0.5) / k,
        )
    };
    for s in shapes {
        let rgb = colour(&s.fill)?;
        let (x0, y0, x1, y1) = corners(s);
        // The pixel columns and rows the shape's box can reach, within the picture.
        let col = |x: f64| ((x - extent.x0) * k).floor().clamp(0.0, width as f64) as usize;
        let row = |y: f64| ((y - extent.y0) * k).floor().clamp(0.0, height as f64) as usize;
        let (i0, i1) = (col(x0), (col(x1) + 1).min(width));
        let (j0, j1) = (row(y0), (row(y1) + 1).min(height));
        for j in j0..j1 {
            for i in i0..i1 {
                let (x, y) = at(i, j);
                let inside = match s.kind {
                    ShapeKind::Rect => x >= x0 && x < x1 && y >= y0 && y < y1,
                    ShapeKind::Circle => {
                        let r = s.w / 2.0;
                        (x - s.x).powi(2) + (y - s.y).powi(2) <= r * r
                    }
                };
                if inside {
                    let o = 3 * (j * width + i);
                    px[o..o + 3].copy_from_slice(&rgb);
                }
            }
        }
    }
    Ok((height, width, px))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_css_hex() {
        assert_eq!(colour("#14f").unwrap(), [0x11, 0x44, 0xff]);
        assert_eq!(colour("#8b5a2b").unwrap(), [0x8b, 0x5a, 0x2b]);
        for bad in ["red", "#12", "#12345g", "14f", "#1234"] {
            assert!(colour(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn cells_and_discs_cover_their_pixels() {
        let wall = Shape::cell(0, 0, "#555");
        let disc = Shape::disc(2, 0, "#d00");
        let e = Extent::of([&wall, &disc]);
        assert_eq!((e.x0, e.y0, e.x1, e.y1), (0.0, 0.0, 2.9, 1.0));
        let (h, w, px) = draw(&e, [&wall, &disc]).unwrap();
        let even = |n: f64| n.ceil() as usize + n.ceil() as usize % 2;
        assert_eq!((h, w), (even(e.scale as f64), even(2.9 * e.scale as f64)));
        let pixel = |i: usize, j: usize| &px[3 * (j * w + i)..3 * (j * w + i) + 3];
        let s = e.scale as usize;
        assert_eq!(pixel(0, 0), [0x55; 3]);
        assert_eq!(pixel(s - 1, s - 1), [0x55; 3]);
        // Between the cell and the disc, the background; the disc's centre red.
        assert_eq!(pixel(s + s / 2, s / 2), BACKGROUND);
        assert_eq!(pixel(2 * s + s / 2, s / 2), [0xdd, 0, 0]);
        // Its corner is outside the disc.
        assert_eq!(pixel((2.1 * s as f64).ceil() as usize, 0), BACKGROUND);
    }
}
