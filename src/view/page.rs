//! The clip's HTML: one self-contained file (three.js r187 from its npm package, bundled
//! with its MIT licence under `vendor/three/`, the clip's script and style, and the data as
//! JSON) that opens offline in any browser with WebGL. Written atomically, and never over a
//! file that is not a clip (a run's own files are never overwritten).

use std::path::Path;

use crate::error::{HarnessError, Result};
use crate::run::files::write_text_atomic;
use crate::view::data::ClipData;

/// The first line of every clip: how a file is recognised as one (and may be replaced).
pub const CLIP_MARK: &str = "<!DOCTYPE html>\n<!-- grasp-harness clip -->";

/// three.js, bundled by `vendor/three/build.sh` (MIT licence in `vendor/three/LICENSE`).
const THREE_JS: &str = include_str!("../../vendor/three/three-clip.min.js");
/// three.js's licence, shipped inside every clip with the code.
const THREE_LICENSE: &str = include_str!("../../vendor/three/LICENSE");
/// The clip's own script: builds the scene from the data and drives the player.
const CLIP_JS: &str = include_str!("clip.js");
/// The clip's style sheet.
const CLIP_CSS: &str = include_str!("clip.css");

/// JSON safe inside a `<script>` element.
fn script_json(text: &str) -> String {
    text.replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026")
}

fn esc(s: &str) -> String {
    crate::analysis::format::esc(s)
}

/// The clip page of `data`.
pub fn clip_html(data: &ClipData) -> Result<String> {
    let json = serde_json::to_string(data).map_err(|e| HarnessError::internal("clip data", e))?;
    let licence = THREE_LICENSE.replace("*/", "* /");
    Ok(format!(
        "{CLIP_MARK}\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>{title}</title>\n<style>{CLIP_CSS}</style>\n\
<script>window.clipErrors=[];window.addEventListener('error',function(e){{window.clipErrors.push(String(e.message));}});</script>\n</head>\n<body>\n\
<div id=\"view\"></div>\n<div id=\"info\"></div>\n<div id=\"side\"></div>\n<div id=\"bar\"></div>\n<pre id=\"errors\"></pre>\n\
<script type=\"application/json\" id=\"clip-data\">{data}</script>\n\
<script>/* three.js licence:\n{licence}*/\n{THREE_JS}</script>\n<script>{CLIP_JS}</script>\n</body>\n</html>\n",
        title = esc(&data.title),
        data = script_json(&json),
    ))
}

/// Whether `path` may be written as a clip: it does not exist, or it is a clip already.
pub fn may_write(path: &Path) -> Result<()> {
    if !path.exists() {
        return Ok(());
    }
    let mut head = vec![0u8; CLIP_MARK.len()];
    let is_clip = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
        .is_ok()
        && head == CLIP_MARK.as_bytes();
    if is_clip {
        Ok(())
    } else {
        Err(HarnessError::arg(
            "--view",
            format!(
                "{}: exists and is not a clip; refusing to overwrite it (choose another file)",
                path.display()
            ),
        ))
    }
}

/// Writes the clip of `data` to `path` (atomically: a temporary file beside it, then
/// renamed), refusing to replace a file that is not a clip. Returns the bytes written.
pub fn write_clip(path: &Path, data: &ClipData) -> Result<u64> {
    may_write(path)?;
    let html = clip_html(data)?;
    write_text_atomic(path, &html, "writing clip")?;
    Ok(html.len() as u64)
}
