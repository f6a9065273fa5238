//! Text that stays legible in print: every figure's text at least 8 pt when the figure is printed
//! 6.5 in wide (a page's text width, 468 pt), whatever its width in pixels, and long lines
//! wrapped to the figure rather than shrunk.

use plotters::coord::Shift;
use plotters::prelude::*;

/// The smallest printed size, points.
pub const MIN_POINTS: f64 = 8.0;
/// The printed width a figure is held to, points (6.5 in).
pub const PRINT_WIDTH_POINTS: f64 = 468.0;
/// plotters writes a font of nominal size N as `font-size` N / 1.24 px in an SVG.
const NOMINAL_PER_PX: f64 = 1.24;

/// The smallest nominal font size (what plotters takes) that prints at ≥ 8 pt on a figure
/// `width` px wide: its SVG size, in px, at least 8 · width / 468.
pub fn min_size(width: u32) -> u32 {
    (MIN_POINTS * width as f64 / PRINT_WIDTH_POINTS * NOMINAL_PER_PX - 1e-9).ceil() as u32
}

/// The sizes one figure draws its text in.
#[derive(Debug, Clone, Copy)]
pub struct Sizes {
    /// Labels, ticks, legends, notes: the smallest legible size.
    pub body: u32,
    /// The chart's title.
    pub title: u32,
}

impl Sizes {
    pub fn for_width(width: u32) -> Self {
        let body = min_size(width);
        Sizes { body, title: body + body / 5 }
    }

    /// Line height of body text, px.
    pub fn line(&self) -> i32 {
        (self.body as f64 * 1.05).ceil() as i32
    }
}

/// An upper estimate of a sans-serif line's width in px at nominal `size`: [`EM_PER_CHAR`] of the
/// font's px size per character.
pub fn text_width(text: &str, size: u32) -> u32 {
    (text.chars().count() as f64 * EM_PER_CHAR * size as f64 / NOMINAL_PER_PX).ceil() as u32
}

/// The average glyph's advance, in em, with a margin. DejaVu Sans (what `sans-serif` is on most
/// Linux systems, and the widest of the usual ones) averages 0.52–0.54 em on the report's notes,
/// paths and captions (rendered by rsvg), capitals 0.66: at 0.5 a long path ran off the figure.
const EM_PER_CHAR: f64 = 0.56;

/// The advance of one monospace glyph in px at nominal `size`. DejaVu Sans Mono (what `monospace`
/// is on most Linux systems) advances 0.602 em a glyph: at 0.6 a table's widest row ran 1 px over.
pub fn monospace_char_width(size: u32) -> f64 {
    MONO_EM_PER_CHAR * size as f64 / NOMINAL_PER_PX
}

const MONO_EM_PER_CHAR: f64 = 0.61;

/// `text` broken at spaces into lines no wider than `width` px at nominal `size`.
pub fn wrap(text: &str, width: u32, size: u32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        // A long word's pieces follow each other without a space.
        for (p, piece) in split_long(word, width, size).into_iter().enumerate() {
            let sep = if line.is_empty() || p > 0 { "" } else { " " };
            let candidate = format!("{line}{sep}{piece}");
            if !line.is_empty() && text_width(&candidate, size) > width {
                lines.push(std::mem::replace(&mut line, piece));
            } else {
                line = candidate;
            }
        }
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(line);
    }
    lines
}

/// A word wider than `width` broken after its `_` and `-` (a sweep's label, a path), so that
/// it wraps too; a word that fits, whole.
fn split_long(word: &str, width: u32, size: u32) -> Vec<String> {
    if text_width(word, size) <= width {
        return vec![word.to_string()];
    }
    let mut pieces = vec![String::new()];
    for ch in word.chars() {
        pieces.last_mut().expect("one piece at least").push(ch);
        if ch == '_' || ch == '-' {
            pieces.push(String::new());
        }
    }
    // Join the pieces back while they fit.
    let mut out: Vec<String> = Vec::new();
    for piece in pieces.into_iter().filter(|p| !p.is_empty()) {
        match out.last_mut() {
            Some(last) if text_width(&format!("{last}{piece}"), size) <= width => last.push_str(&piece),
            _ => out.push(piece),
        }
    }
    out
}

/// Height in px that `notes` take under a figure `width` px wide, each wrapped.
pub fn notes_height(notes: &[String], width: u32, sizes: Sizes) -> u32 {
    let lines: usize = notes.iter().map(|n| wrap(n, width - 40, sizes.body).len()).sum();
    lines as u32 * sizes.line() as u32 + 12
}

/// Draw `notes` in grey body text on `area` (a figure `width` px wide), each wrapped to it.
pub fn draw_notes<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    notes: &[String],
    width: u32,
    sizes: Sizes,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", sizes.body).into_font().color(&RGBColor(60, 60, 60));
    let lines = notes.iter().flat_map(|n| wrap(n, width - 40, sizes.body));
    for (j, line) in lines.enumerate() {
        area.draw(&Text::new(line, (20, 4 + sizes.line() * j as i32), font.clone()))?;
    }
    Ok(())
}

/// Draw `text` wrapped to `width` px from (`x`, `y`) down, in `font`'s size `size`; the y after it.
pub fn draw_wrapped<'a, DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    (x, y): (i32, i32),
    width: u32,
    size: u32,
    font: impl Into<TextStyle<'a>>,
) -> Result<i32, DrawingAreaErrorKind<DB::ErrorType>> {
    let font = font.into();
    let line = (size as f64 * 1.05).ceil() as i32;
    let lines = wrap(text, width, size);
    for (j, l) in lines.iter().enumerate() {
        area.draw(&Text::new(l.clone(), (x, y + line * j as i32), font.clone()))?;
    }
    Ok(y + line * lines.len() as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_minimum_size_prints_at_eight_points_and_one_less_would_not() {
        for width in [600, 1000, 1040, 1200, 1300, 1900] {
            let px = |nominal: u32| nominal as f64 / NOMINAL_PER_PX;
            let needed = MIN_POINTS * width as f64 / PRINT_WIDTH_POINTS;
            assert!(px(min_size(width)) >= needed, "{width}");
            assert!(px(min_size(width) - 1) < needed, "{width}");
        }
        // A 1000-px figure needs 17.1 px (nominal 22), a 1300-px one 22.2 px (nominal 28).
        assert_eq!((min_size(1000), min_size(1300)), (22, 28));
    }

    #[test]
    fn wrapping_keeps_every_word_in_order_and_lines_within_the_width() {
        let text = "budget: reduced — experiments/paper-2core/halfcheetah_flip.toml, 35 episodes of 1000 steps, 43 simulations";
        let lines = wrap(text, 400, 22);
        assert!(lines.len() > 1);
        // Every character in order (a word too wide for a line, the path here, broken inside).
        assert_eq!(lines.concat().replace(' ', ""), text.replace(' ', ""));
        assert!(lines.iter().all(|l| text_width(l, 22) <= 400), "{lines:?}");
        assert_eq!(wrap("short", 400, 22), vec!["short".to_string()]);
        // A label with no spaces wider than the width breaks after its underscores and hyphens.
        let label = "mcts-random__action_repeat-1";
        let lines = wrap(label, 180, 22);
        assert!(lines.len() > 1 && lines.concat() == label, "{lines:?}");
    }
}
