//! Script control: `variable` and `include`.

use super::*;

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "variable" => |it, w| it.cmd_variable(w),
        "include" => cmd_include,
        _ => return None,
    };
    Some(run(it, w))
}

/// `include`.
fn cmd_include(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let f = it.arg(w, 1, "file name")?;
    let p = it.root.join(f);
    let text = std::fs::read_to_string(&p)
        .map_err(|e| it.err(format!("include file {}: {e}", p.display())))?;
    it.note_input(f, text.as_bytes());
    if it.include_depth > 16 {
        return Err(it.err("includes nested too deep"));
    }
    let (file, line, txt) = (it.file.clone(), it.line, it.text.clone());
    it.include_depth += 1;
    it.exec_text(&p, &text)?;
    it.include_depth -= 1;
    (it.file, it.line, it.text) = (file, line, txt);
    Ok(())
}
