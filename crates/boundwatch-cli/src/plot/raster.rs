//! PNG from a figure's SVG with resvg, its text drawn with the bundled font: the font database
//! holds that one font (no system fonts are loaded) and names it as the generic families.

use resvg::{tiny_skia, usvg};
use std::sync::{Arc, OnceLock};

/// The database with the bundled font, and its family name.
fn fonts() -> Result<&'static (Arc<usvg::fontdb::Database>, String), String> {
    static FONTS: OnceLock<Result<(Arc<usvg::fontdb::Database>, String), String>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_font_data(epaint_default_fonts::UBUNTU_LIGHT.to_vec());
            let family = db
                .faces()
                .next()
                .and_then(|face| face.families.first())
                .map(|(name, _)| name.clone())
                .ok_or_else(|| "the bundled font (Ubuntu Light) cannot be read".to_string())?;
            db.set_sans_serif_family(family.clone());
            db.set_serif_family(family.clone());
            Ok((Arc::new(db), family))
        })
        .as_ref()
        .map_err(Clone::clone)
}

/// The SVG drawn on a white pixmap of its size.
pub fn pixmap(svg: &str) -> Result<tiny_skia::Pixmap, String> {
    let (db, family) = fonts()?;
    let options = usvg::Options { font_family: family.clone(), fontdb: Arc::clone(db), ..usvg::Options::default() };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| format!("the figure's SVG: {e}"))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| format!("a {}×{} image cannot be made", size.width(), size.height()))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    // plotters puts lines on whole pixel coordinates: half a pixel over, a 1-pixel line covers
    // one row of pixels instead of two half-tone ones
    resvg::render(&tree, tiny_skia::Transform::from_translate(0.5, 0.5), &mut pixmap.as_mut());
    Ok(pixmap)
}

/// The PNG file's bytes.
pub fn png(svg: &str) -> Result<Vec<u8>, String> {
    pixmap(svg)?.encode_png().map_err(|e| format!("PNG encoding: {e}"))
}
