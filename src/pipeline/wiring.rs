//! Where the pipeline meets the other stages' code: the tables (crate `reduced_models`,
//! `comminute tables`), the mill (`comminute::mill`) and the table-driven PBE kernels
//! (`comminute::pbe::from_tables`).

use super::cache::{self, KeyBuilder, StageOutcome};
use super::context::Ctx;
use super::scene::Scene;
use crate::error::{Error, Result};
use crate::pbe::{Breakage, Grid};
use crate::plot::{Curve, PlotSpec, Scale};
use std::fs;
use std::path::{Path, PathBuf};

/// A plot description with owned strings (for plots built away from their labels).
#[derive(Debug, Clone)]
pub struct OwnedSpec {
    /// Caption.
    pub title: String,
    /// x label with unit.
    pub x_label: String,
    /// y label with unit.
    pub y_label: String,
    /// x scale.
    pub x_scale: Scale,
    /// y scale.
    pub y_scale: Scale,
}

impl OwnedSpec {
    /// Borrows as a [`PlotSpec`].
    pub fn as_spec(&self) -> PlotSpec<'_> {
        PlotSpec {
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            x_scale: self.x_scale,
            y_scale: self.y_scale,
        }
    }
}

/// The tables directory of the scene and the config that builds it.
pub fn tables_paths(scene: &Scene) -> Result<(PathBuf, Option<PathBuf>)> {
    let m = scene
        .file
        .material
        .as_ref()
        .ok_or_else(|| Error::Internal("tables: no [material]".into()))?;
    Ok((
        scene.resolve(m.tables.get_ref()),
        m.tables_config.as_ref().map(|c| scene.resolve(c.get_ref())),
    ))
}

fn missing_tables_error(scene: &Scene, dir: &Path, config: Option<&Path>, why: &str) -> Error {
    let how = match config {
        Some(c) => format!(
            "build them with `comminute tables build {} --out {}` (or rerun with --build-tables)",
            c.display(),
            dir.display()
        ),
        None => format!(
            "build them with `comminute tables build CONFIG --out {}` (name CONFIG as \
             material.tables_config in the scene to use --build-tables)",
            dir.display()
        ),
    };
    Error::input(format!(
        "{}: material.tables = {}: {why}; {how}",
        scene.origin,
        dir.display()
    ))
}

/// The tables stage: checks that the material's tables exist and load (or builds them with
/// `--build-tables`), and keeps a copy of the files used in the run directory (what the report
/// shows and the later stages read). Its key is the content hash of the tables directory.
pub fn tables_stage(ctx: &Ctx) -> Result<StageOutcome> {
    let scene = ctx.scene;
    let (dir, config) = tables_paths(scene)?;
    let exists = dir.is_dir()
        && cache::list_files(&dir)
            .map(|f| !f.is_empty())
            .unwrap_or(false);
    if let Err(e) = check_tables(&dir) {
        let why = if exists {
            format!("unusable: {e}")
        } else {
            "no such table directory".to_string()
        };
        if !ctx.build_tables {
            return Err(missing_tables_error(scene, &dir, config.as_deref(), &why));
        }
        let Some(config) = config.as_ref() else {
            return Err(missing_tables_error(
                scene,
                &dir,
                None,
                &format!("{why}, and no material.tables_config to build them from"),
            ));
        };
        build_tables(ctx, config, &dir)?;
        check_tables(&dir).map_err(|e| {
            missing_tables_error(
                scene,
                &dir,
                Some(config),
                &format!("unusable after the build: {e}"),
            )
        })?;
    }
    let mut key = KeyBuilder::new("tables");
    for rel in cache::list_files(&dir)? {
        key.file(&rel.to_string_lossy(), &dir.join(&rel))?;
    }
    cache::run_stage(
        &ctx.stage_dir("tables"),
        "tables",
        &key.finish(),
        ctx.force,
        |work| {
            for rel in cache::list_files(&dir)? {
                let dst = work.join(&rel);
                if let Some(p) = dst.parent() {
                    fs::create_dir_all(p).map_err(|e| Error::io(p, e))?;
                }
                fs::copy(dir.join(&rel), &dst).map_err(|e| Error::io(&dst, e))?;
            }
            Ok(())
        },
    )
}

/// Runs `comminute tables build CONFIG --out DIR` (the sweep; resumable: cases finished by an
/// interrupted build are kept in DIR).
fn build_tables(ctx: &Ctx, config: &Path, dir: &Path) -> Result<()> {
    ctx.out.say(format!(
        "tables: {} missing, building: comminute tables build {} --out {}",
        dir.display(),
        config.display(),
        dir.display()
    ));
    let res = crate::tables::Resolved::read(config)?;
    let rep = crate::tables::build(
        &res,
        dir,
        None,
        None,
        crate::tables::git_revision(),
        ctx.out,
    )?;
    if rep.tables.is_empty() {
        return Err(Error::Internal(format!(
            "tables build {}: {} of {} cases present, no tables written",
            dir.display(),
            rep.cases_present,
            rep.cases_total
        )));
    }
    Ok(())
}

/// Loads the tables a run needs, with their unit and axis checks (crate `reduced_models`): the
/// capture table, and the compression tables (the stressing model) or, without them, the
/// fracture and fragment tables (the energy-indexed rates).
fn check_tables(dir: &Path) -> Result<()> {
    let e = |e: reduced_models::TableError| Error::input(e.to_string());
    if reduced_models::Compression::present(dir) {
        reduced_models::Compression::read(dir).map_err(e)?;
    } else {
        reduced_models::FractureProbability::read(dir).map_err(e)?;
        reduced_models::FragmentDistribution::read(dir).map_err(e)?;
    }
    reduced_models::CaptureProbability::read(dir).map_err(e)?;
    Ok(())
}

/// The product and process conditions of the table lookups: the scene's material (Df, bond
/// strength, moduli, out-of-range policy) and the mill's fluid viscosity.
pub fn conditions(scene: &Scene) -> Result<crate::pbe::from_tables::Conditions> {
    let m = scene
        .file
        .material
        .as_ref()
        .ok_or_else(|| Error::Internal("rates: no [material]".into()))?;
    let need = |v: Option<f64>, key: &str| {
        v.ok_or_else(|| {
            Error::input(format!(
                "{}: [material]: missing field `{key}`: the table-driven rates need it (a point \
                 on the tables' {key} axis)",
                scene.origin
            ))
        })
    };
    let ms = super::mill_stage::mill_scene(scene)?;
    let power_law = ms.fluid.as_ref().and_then(|f| f.power_law);
    let viscosity_pa_s = ms.fluid.as_ref().map(|f| f.viscosity_pa_s).ok_or_else(|| {
        Error::input(format!(
            "{}: the mill scene is dry (no [fluid]); the capture table is indexed by the fluid \
             viscosity, so table-driven rates need a wet mill",
            scene.origin
        ))
    })?;
    Ok(crate::pbe::from_tables::Conditions {
        df: need(m.df.as_ref().map(|q| q.value), "df")?,
        bond_strength_pa: need(
            m.bond_strength_pa.as_ref().map(|q| q.value),
            "bond_strength_pa",
        )?,
        viscosity_pa_s,
        power_law,
        young_product_pa: m.young_modulus_pa.value,
        young_media_pa: m
            .media_young_modulus_pa
            .as_ref()
            .map(|q| q.value)
            .unwrap_or(ms.material.youngs_pa),
        policy: m.policy(),
    })
}

/// `S(x)` at the pivots of `grid` from the tables (in `tables_dir`) and the mill's stress
/// energy distribution (in `mill_dir`), with a description of the source
/// (`pbe::from_tables`).
pub fn table_rates(
    scene: &Scene,
    grid: &Grid,
    tables_dir: &Path,
    mill_dir: &Path,
) -> Result<(Vec<f64>, String)> {
    let c = conditions(scene)?;
    let (rate, _) = crate::pbe::from_tables::rates_from_tables(tables_dir, mill_dir, &c, grid)?;
    Ok((
        crate::pbe::from_tables::rates_on(&rate, grid),
        format!(
            "tables x mill stress energies: Df {}, bond strength {} Pa, viscosity {} Pa s, Y_P {} \
             Pa, Y_GM {} Pa, outside the tables: {:?}",
            c.df,
            c.bond_strength_pa,
            c.viscosity_pa_s,
            c.young_product_pa,
            c.young_media_pa,
            c.policy
        ),
    ))
}

/// Volume of one primary (m^3) when the tables hold the strain-indexed compression tables.
pub fn primary_volume_m3(tables_dir: &Path) -> Result<Option<f64>> {
    if !reduced_models::Compression::present(tables_dir) {
        return Ok(None);
    }
    let c =
        reduced_models::Compression::read(tables_dir).map_err(|e| Error::input(e.to_string()))?;
    Ok(Some(
        4.0 / 3.0 * std::f64::consts::PI * c.primary_radius_m.powi(3),
    ))
}

/// The primary volume (m^3) a strain-indexed rates stage used (`primary.json`), if any.
pub fn primary_volume_m3_of_rates(rates_dir: &Path) -> Result<Option<f64>> {
    let p = rates_dir.join("primary.json");
    if !p.is_file() {
        return Ok(None);
    }
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?)
            .map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
    Ok(v["primary_volume_m3"].as_f64())
}

/// Checks the scene's point on the compression tables' material axes (`material.df`,
/// `material.bond_strength_pa`): outside them only with `outside_tables = "clamp"`.
fn check_material_axes(scene: &Scene, c: &reduced_models::Compression) -> Result<()> {
    let m = scene
        .file
        .material
        .as_ref()
        .ok_or_else(|| Error::Internal("rates: no [material]".into()))?;
    if m.policy() == reduced_models::OutOfRange::Clamp {
        return Ok(());
    }
    let checks = [
        (
            "material.bond_strength_pa",
            m.bond_strength_pa
                .as_ref()
                .map(|q| (q.value, q.span.clone())),
            0,
            "Pa",
        ),
        (
            "material.df",
            m.df.as_ref().map(|q| (q.value, q.span.clone())),
            1,
            "",
        ),
    ];
    for (key, q, axis, unit) in checks {
        let Some((value, span)) = q else { continue };
        let pts = &c.axis(axis).points;
        let (lo, hi) = (pts[0], pts[pts.len() - 1]);
        if !(value >= lo && value <= hi) {
            return Err(scene.error_at(
                span,
                &format!(
                    "{key} = {value} {unit}: outside the tables' {} axis {lo} .. {hi} {unit} \
                     (compression.json); use a material inside them or outside_tables = \"clamp\"",
                    c.axis(axis).name
                ),
            ));
        }
    }
    Ok(())
}

/// What [`strain_rates`] gives: the rates, a line saying where they came from, the rates with
/// every contact taken head-on (when the capture table has the sliding axis and the mill logged
/// the sliding), and warnings.
pub type StrainRates = (
    crate::pbe::from_tables::StressingRates,
    String,
    Option<Vec<f64>>,
    Vec<String>,
);

/// The strain-indexed rates (DESIGN 3.5a/3.6, `pbe::from_tables::stressing_rates`) of the scene
/// on `grid`, with a description of the source.
pub fn strain_rates(
    scene: &Scene,
    grid: &Grid,
    tables_dir: &Path,
    mill_dir: &Path,
) -> Result<StrainRates> {
    let e = |e: reduced_models::TableError| Error::input(e.to_string());
    let c = conditions(scene)?;
    let comp = reduced_models::Compression::read(tables_dir).map_err(e)?;
    check_material_axes(scene, &comp)?;
    let cap = reduced_models::CaptureProbability::read(tables_dir).map_err(e)?;
    let ms = super::mill_stage::mill_scene(scene)?;
    let mut warnings = Vec::new();
    // The capture table's suspension against the mill's: P_S depends on the fluid density
    // through the beads' added mass and Stokes number.
    let table_rho = cap.table.meta.extra["fluid_density_kg_m3"].as_f64();
    if let (Some(t), Some(f)) = (table_rho, ms.fluid.as_ref().map(|f| f.density_kg_m3)) {
        if (t / f - 1.0).abs() > 0.01 {
            warnings.push(format!(
                "the capture table was built for a fluid density of {t} kg/m3, the mill's \
                 suspension has {f} kg/m3 (rebuild the table with capture.fluid_density_kg_m3 \
                 = {f})"
            ));
        }
    }
    let mill = crate::pbe::from_tables::MillContacts::read(
        mill_dir,
        c.young_media_pa,
        ms.material.poisson,
    )?;
    let sr = crate::pbe::from_tables::stressing_rates(&comp, &cap, &mill, &c, grid)?;
    // With a sliding capture table and the mill's sliding split: the same rates head-on, to
    // say what the sliding changes.
    let sliding_logged = mill
        .classes
        .iter()
        .any(|cc| cc.sliding.iter().any(|v| !v.is_empty()));
    let head_on = if cap.has_sliding() && sliding_logged {
        let mut m = mill.clone();
        for cc in &mut m.classes {
            cc.sliding.clear();
        }
        Some(crate::pbe::from_tables::stressing_rates(&comp, &cap, &m, &c, grid)?.rate_per_s)
    } else {
        None
    };
    Ok((
        sr,
        format!(
            "compression tables x capture table x mill {} (bead-bead, bead-chamber, \
             bead-stirrer; per suspension volume {:.4e} m3): Df {}, bond strength {} Pa, \
             viscosity {} Pa s, media modulus {} Pa",
            mill.counted.name(),
            mill.suspension_volume_m3,
            c.df,
            c.bond_strength_pa,
            c.viscosity_pa_s,
            c.young_media_pa
        ),
        head_on,
        warnings,
    ))
}

/// Writes what a strain-indexed rates stage adds: `breakage.csv` (class, xi, cum_mass),
/// `terms.csv` (every term of every class's rate) and `primary.json`.
pub fn write_strain_outputs(
    dir: &Path,
    grid: &Grid,
    sr: &crate::pbe::from_tables::StressingRates,
) -> Result<()> {
    use std::fmt::Write as _;
    let mut b = String::from("class,xi,cum_mass\n");
    for i in 0..grid.len() {
        let (xi, cum) = sr.breakage.curve(i);
        for (x, c) in xi.iter().zip(cum) {
            let _ = writeln!(b, "{i},{x:e},{c:e}");
        }
    }
    let w = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        fs::write(&p, bytes).map_err(|e| Error::io(&p, e))
    };
    w("breakage.csv", b.as_bytes())?;
    let mut t = String::from(
        "class,d_um,contact,contact_index,se_j,velocity_m_s,stresses_per_s,active_volume_m3,p_s,\
         p_b,mean_strain,energy_limited_share,rate_per_s,rate_outside_tables_per_s\n",
    );
    let kinds = ["bead-bead", "bead-chamber", "bead-stirrer"];
    for r in &sr.terms {
        let _ = writeln!(
            t,
            "{},{:e},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            r.class,
            crate::pbe::psd::diameter_um_of_volume(grid.x(r.class)),
            kinds.get(r.contact).unwrap_or(&"?"),
            r.contact,
            r.se_j,
            r.velocity_m_s,
            r.stresses_per_s,
            r.active_volume_m3,
            r.p_s,
            r.p_b,
            r.mean_strain,
            r.energy_limited_share,
            r.rate_per_s,
            r.outside_per_s
        );
    }
    w("terms.csv", t.as_bytes())?;
    w(
        "primary.json",
        serde_json::json!({ "primary_volume_m3": sr.primary_volume_m3 })
            .to_string()
            .as_bytes(),
    )
}

/// The class breakage functions a strain-indexed rates stage wrote (`breakage.csv`).
pub fn read_class_breakage(rates_dir: &Path, grid: &Grid) -> Result<Box<dyn Breakage>> {
    let p = rates_dir.join("breakage.csv");
    let (h, c) = super::columns::read_columns(&p)?;
    let idx = |n: &str| {
        h.iter()
            .position(|x| x == n)
            .ok_or_else(|| Error::input(format!("{}: missing column '{n}'", p.display())))
    };
    let (ci, xi, cm) = (idx("class")?, idx("xi")?, idx("cum_mass")?);
    let mut curves = vec![(Vec::new(), Vec::new()); grid.len()];
    for (r, &k) in c[ci].iter().enumerate() {
        if !(k >= 0.0 && (k as usize) < grid.len()) {
            return Err(Error::input(format!(
                "{}: row {}: class {k}",
                p.display(),
                r + 2
            )));
        }
        curves[k as usize].0.push(c[xi][r]);
        curves[k as usize].1.push(c[cm][r]);
    }
    let v_p = primary_volume_m3_of_rates(rates_dir)?.ok_or_else(|| {
        Error::input(format!(
            "{}: missing",
            rates_dir.join("primary.json").display()
        ))
    })?;
    Ok(Box::new(crate::pbe::from_tables::ClassBreakage::new(
        grid.pivots().to_vec(),
        curves,
        v_p,
    )?))
}

/// The breakage function from the fragment table (pooled over the aggregate sizes at the
/// product's Df and bond strength).
pub fn table_breakage(scene: &Scene, tables_dir: &Path) -> Result<Box<dyn Breakage>> {
    let c = conditions(scene)?;
    let (xi, cum) = reduced_models::FragmentDistribution::read(tables_dir)
        .map_err(|e| Error::input(e.to_string()))?
        .pooled(c.df, c.bond_strength_pa, c.policy)
        .map_err(|e| Error::input(e.to_string()))?;
    Ok(Box::new(crate::pbe::TabulatedBreakage::new(xi, cum)?))
}

/// One plot of a table: `(id, caption, spec, curves)`.
pub type TablePlot = (String, String, OwnedSpec, Vec<Curve>);

/// Curves of column `column` of `t` against axis `x_axis`, one per point of `curve_axis` (at
/// most 5, spread over the axis), the other axes held at their middle point.
fn slices(
    t: &reduced_models::Table,
    column: &str,
    x_axis: &str,
    curve_axis: &str,
) -> Result<(Vec<Curve>, String)> {
    let e = |e: reduced_models::TableError| Error::input(e.to_string());
    let c = t.column(column).map_err(e)?;
    let (xa, ca) = (t.axis(x_axis).map_err(e)?, t.axis(curve_axis).map_err(e)?);
    let shape = t.shape();
    let mut idx: Vec<usize> = shape.iter().map(|n| n / 2).collect();
    let held: Vec<String> = t
        .meta
        .axes
        .iter()
        .enumerate()
        .filter(|(d, _)| *d != xa && *d != ca)
        .map(|(d, a)| axis_value(a, a.points[idx[d]]))
        .collect();
    let n = shape[ca];
    let picks: Vec<usize> = if n <= 5 {
        (0..n).collect()
    } else {
        (0..5).map(|k| k * (n - 1) / 4).collect()
    };
    let axis = &t.meta.axes[ca];
    let curves = picks
        .into_iter()
        .map(|j| {
            idx[ca] = j;
            let pts = (0..shape[xa])
                .map(|i| {
                    idx[xa] = i;
                    (t.meta.axes[xa].points[i], t.get(c, &idx))
                })
                .collect();
            (axis_value(axis, axis.points[j]), pts)
        })
        .collect();
    Ok((curves, held.join(", ")))
}

/// The fitted `P_B(SE)` of the fracture table at up to five fractal dimensions (the other axes
/// at their middle node), each drawn from its fitted curve at 120 energies over the axis.
fn fitted_fracture_curves(f: &reduced_models::FractureProbability) -> Result<(Vec<Curve>, String)> {
    let t = &f.table;
    let axes = &t.meta.axes;
    let mid = |d: usize| axes[d].points[axes[d].points.len() / 2];
    let (bond, n) = (mid(0), mid(2));
    let se = &axes[3].points;
    let (lo, hi) = (se[0], se[se.len() - 1]);
    let dfs = &axes[1].points;
    let picks: Vec<f64> = if dfs.len() <= 5 {
        dfs.clone()
    } else {
        (0..5).map(|k| dfs[k * (dfs.len() - 1) / 4]).collect()
    };
    let mut curves = Vec::new();
    for df in picks {
        let pts = (0..120)
            .map(|i| {
                let e = lo * (hi / lo).powf(i as f64 / 119.0);
                f.p_b(e, n, df, bond, reduced_models::OutOfRange::Clamp)
                    .map(|p| (e, p))
                    .map_err(|e| Error::input(e.to_string()))
            })
            .collect::<Result<Vec<_>>>()?;
        curves.push((axis_value(&axes[1], df), pts));
    }
    Ok((
        curves,
        format!(
            "{}, {}",
            axis_value(&axes[0], bond),
            axis_value(&axes[2], n)
        ),
    ))
}

/// `name = value unit` with the value in at most four significant digits (no unit for a
/// dimensionless axis).
fn axis_value(a: &reduced_models::Axis, v: f64) -> String {
    let v = crate::plot::tick_label(&v);
    match a.unit.as_str() {
        "1" | "" => format!("{} = {v}", a.name),
        u => format!("{} = {v} {u}", a.name),
    }
}

/// Plots of the tables used: compression, fracture and fragments, drag when present, capture.
pub fn table_plots(tables_dir: &Path) -> Result<Vec<TablePlot>> {
    let e = |e: reduced_models::TableError| Error::input(e.to_string());
    let mut out = Vec::new();
    let spec = |title: &str, x: &str, y: &str, xs: Scale| OwnedSpec {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        x_scale: xs,
        y_scale: Scale::Linear,
    };
    if reduced_models::Compression::present(tables_dir) {
        let c = reduced_models::Compression::read(tables_dir).map_err(e)?;
        let (curves, held) = slices(&c.table, "p_b", "strain", "n_primaries")?;
        out.push((
            "table-compression".into(),
            format!("Compression table: P_B against the plates' strain ({held})."),
            spec(
                "Breakage probability under compression",
                "strain (1)",
                "P_B",
                Scale::Linear,
            ),
            curves,
        ));
    }
    if reduced_models::Table::paths(tables_dir, "fracture")
        .1
        .is_file()
    {
        let f = reduced_models::FractureProbability::read(tables_dir).map_err(e)?;
        let (curves, held) = fitted_fracture_curves(&f)?;
        out.push((
            "table-fracture".into(),
            format!("Fracture table: fitted P_B against stress energy ({held})."),
            spec(
                "Fracture probability",
                "stress energy (J)",
                "P_B",
                Scale::Log,
            ),
            curves,
        ));
        let fr = reduced_models::FragmentDistribution::read(tables_dir).map_err(e)?;
        let (curves, held) = slices(&fr.table, "cum_mass", "xi", "df")?;
        out.push((
            "table-fragments".into(),
            format!("Fragment table: cumulative fragment mass B(xi = x/y) ({held})."),
            spec(
                "Fragment distribution",
                "xi = fragment/parent mass",
                "B(xi)",
                Scale::Log,
            ),
            curves,
        ));
    }
    let c = reduced_models::CaptureProbability::read(tables_dir).map_err(e)?;
    let (curves, held) = slices(&c.table, "p_s", "velocity", "size")?;
    out.push((
        "table-capture".into(),
        format!("Capture table: P_S against bead approach velocity ({held})."),
        spec("Capture probability", "velocity (m/s)", "P_S", Scale::Log),
        curves,
    ));
    if reduced_models::Table::paths(tables_dir, "drag").1.is_file() {
        let d = reduced_models::DragCorrection::read(tables_dir).map_err(e)?;
        let (curves, held) = slices(&d.table, "rh_over_rg", "df", "n_primaries")?;
        out.push((
            "table-drag".into(),
            if held.is_empty() {
                "Drag table: Rh/Rg against Df.".to_string()
            } else {
                format!("Drag table: Rh/Rg against Df ({held}).")
            },
            spec(
                "Drag correction",
                "fractal dimension Df",
                "Rh/Rg",
                Scale::Linear,
            ),
            curves,
        ));
    }
    Ok(out)
}

/// Mass of product solids in the mill (kg), `None` for a dry mill (see
/// [`super::mill_stage::product_mass_kg`]).
pub fn product_mass_kg(scene: &Scene, mill_dir: &Path) -> Result<Option<f64>> {
    super::mill_stage::product_mass_kg(scene, mill_dir)
}
