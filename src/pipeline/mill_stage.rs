//! The mill stage: `comminute::mill::run` on the scene's mill (a file or inline `[mill.scene]`)
//! with the scene's overrides. Its key: the mill scene as parsed (JSON), the content of every file
//! it reads (meshes, bead bed, reference), the overrides.

use super::cache::{self, KeyBuilder, StageOutcome};
use super::context::Ctx;
use super::scene::Scene;
use crate::error::{Error, Result};
use crate::mill::{MillOptions, MillScene};
use serde::Deserialize;

/// Only `[mill.scene]` of a run scene, typed, so that its errors carry lines of the run scene.
#[derive(Deserialize)]
struct InlineDoc {
    #[allow(dead_code)]
    mill: InlineMill,
}

#[derive(Deserialize)]
struct InlineMill {
    #[allow(dead_code)]
    scene: MillScene,
}

/// The mill scene of a run scene.
pub fn mill_scene(scene: &Scene) -> Result<MillScene> {
    let m = scene
        .file
        .mill
        .as_ref()
        .ok_or_else(|| Error::Internal("mill: no [mill]".into()))?;
    if let Some(file) = &m.file {
        let path = scene.resolve(file.get_ref());
        if !path.is_file() {
            return Err(scene.error_at(
                file.span(),
                &format!("mill.file = {}: no such file", path.display()),
            ));
        }
        return MillScene::from_toml_file(&path);
    }
    let table = m
        .scene
        .as_ref()
        .ok_or_else(|| Error::Internal("mill: neither file nor scene".into()))?;
    // Typed parse of the whole run scene: unknown keys, missing fields and wrong types in
    // [mill.scene] get the line in the run scene.
    if let Err(e) = toml::from_str::<InlineDoc>(&scene.text) {
        let msg = format!("[mill.scene]: {}", e.message().trim());
        return Err(match e.span() {
            Some(s) => scene.error_at(s, &msg),
            None => Error::input(format!("{}: {msg}", scene.origin)),
        });
    }
    let text = toml::to_string(table.get_ref())
        .map_err(|e| Error::Internal(format!("mill scene: {e}")))?;
    // Checks and paths relative to the run scene's directory.
    MillScene::from_toml_str(&text, &scene.base_dir)
        .map_err(|e| Error::input(format!("{}: [mill.scene]: {e}", scene.origin)))
}

/// Runs the mill stage.
pub fn mill_stage(ctx: &Ctx) -> Result<StageOutcome> {
    let scene = ctx.scene;
    let ms = mill_scene(scene)?;
    let m = scene.file.mill.as_ref().expect("checked by mill_scene");
    let tip = m.tip_speed_m_s.as_ref().map(|q| q.value);
    let duration = m.duration_s.as_ref().map(|q| q.value);
    let mut key = KeyBuilder::new("mill");
    key.json("scene", &ms)?;
    key.json("tip_speed_m_s", &tip)?;
    key.json("duration_s", &duration)?;
    let files = [
        ("chamber_stl", ms.geometry.chamber_stl.clone()),
        ("stirrer_stl", ms.geometry.stirrer_stl.clone()),
        ("beads.file", ms.beads.file.clone()),
    ];
    for (label, p) in files {
        if let Some(p) = p {
            let path = ms.resolve(&p);
            if path.is_file() {
                key.file(label, &path)?;
            }
        }
    }
    let opts = MillOptions {
        tip_speed_m_s: tip,
        duration_s: duration,
        progress: !ctx.out.quiet,
        yes: ctx.out.yes,
        ..MillOptions::default()
    };
    cache::run_stage(
        &ctx.stage_dir("mill"),
        "mill",
        &key.finish(),
        ctx.force,
        |work| crate::mill::run(&ms, work, &opts).map(|_| ()),
    )
}

/// Mass of product solids in the mill (kg): the suspension fills the free volume between the
/// beads, `V_s = V_free - N_beads pi d^3/6`, at the solids mass fraction `w` of the scene:
/// `m_P = w rho_s V_s` with `1/rho_s = w/rho_P + (1 - w)/rho_fluid`. `None` for a dry mill.
pub fn product_mass_kg(scene: &Scene, mill_dir: &std::path::Path) -> Result<Option<f64>> {
    let ms = mill_scene(scene)?;
    let Some(fluid) = &ms.fluid else {
        return Ok(None);
    };
    let p = mill_dir.join("summary.json");
    let v = crate::io::read_json(&p)?;
    let get = |k: &str| {
        v[k].as_f64()
            .ok_or_else(|| Error::input(format!("{}: no number {k}", p.display())))
    };
    let (vfree, n, d) = (
        get("chamber_volume_m3")?,
        get("n_beads")?,
        get("bead_diameter_m")?,
    );
    let vs = vfree - n * std::f64::consts::PI / 6.0 * d.powi(3);
    let w = scene.file.product.solids_mass_fraction.value;
    let rho_p = scene.file.product.density_kg_m3.value;
    let rho_s = 1.0 / (w / rho_p + (1.0 - w) / fluid.density_kg_m3);
    if vs <= 0.0 {
        return Err(Error::input(format!(
            "{}: no free volume for the suspension ({vfree} m3 less {n} beads of {d} m)",
            p.display()
        )));
    }
    Ok(Some(w * rho_s * vs))
}
