//! The model set-up commands: `units`, `dimension`, `boundary`, `neighbor`, `neigh_modify`,
//! `pair_style`, `pair_coeff`, `timestep`.

use super::*;

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "units" => cmd_units,
        "dimension" => cmd_dimension,
        "boundary" => cmd_boundary,
        "neighbor" => cmd_neighbor,
        "neigh_modify" => cmd_neigh_modify,
        "pair_style" => cmd_pair_style,
        "pair_coeff" => cmd_pair_coeff,
        "timestep" => cmd_timestep,
        _ => return None,
    };
    Some(run(it, w))
}

/// `units`.
fn cmd_units(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    match w.get(1).map(String::as_str) {
        Some("si") => Ok(()),
        _ => Err(it.err("only 'units si' is supported")),
    }
}

/// `dimension`.
fn cmd_dimension(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    match w.get(1).map(String::as_str) {
        Some("3") => Ok(()),
        _ => Err(it.err("only 'dimension 3' is supported")),
    }
}

/// `boundary`.
fn cmd_boundary(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    if w.len() != 4 || w[1..].iter().any(|b| b.contains('p')) {
        return Err(it.err("only non-periodic boundaries (f or m) are supported"));
    }
    Ok(())
}

/// `neighbor`.
fn cmd_neighbor(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let s = it.num(it.arg(w, 1, "skin")?)?;
    if s < 0.0 {
        return Err(it.err(format!("negative skin {s}")));
    }
    if w.get(2).map(String::as_str) != Some("bin") {
        return Err(it.err("only 'neighbor SKIN bin' is supported"));
    }
    it.skin = Some(s);
    if let Some(sim) = &mut it.sim {
        sim.neighbors.skin = s;
    }
    Ok(())
}

/// `neigh_modify`.
fn cmd_neigh_modify(_: &mut Interp<'_>, _: &[String]) -> Result<()> {
    Ok(())
}

/// `pair_style`.
fn cmd_pair_style(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let ok = w.len() >= 6
        && w[1] == "gran"
        && w[2] == "model"
        && w[3] == "hertz"
        && w[4] == "tangential"
        && w[5] == "history"
        && it.model_options_off(&w[6..]);
    if !ok {
        return Err(it.err("only 'pair_style gran model hertz tangential history' is supported"));
    }
    it.pair_style = true;
    Ok(())
}

/// `pair_coeff`.
fn cmd_pair_coeff(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    if w.len() == 3 && w[1] == "*" && w[2] == "*" {
        Ok(())
    } else {
        Err(it.err("only 'pair_coeff * *' is supported"))
    }
}

/// `timestep`.
fn cmd_timestep(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let dt = it.num(it.arg(w, 1, "time step")?)?;
    if dt <= 0.0 {
        return Err(it.err(format!("time step {dt} must be positive")));
    }
    it.dt = Some(dt);
    if let Some(sim) = &mut it.sim {
        sim.dt = dt;
    }
    Ok(())
}
