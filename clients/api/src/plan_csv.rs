//! The plan as CSV: one row per sample, one column per quantity, units in the headers.
//!
//! Why it exists: `redres plan --format csv` and `GET /v1/jobs/{id}/plan` with
//! `Accept: text/csv` must write the same table, and the CLI and the HTTP layer must not depend
//! on each other; this crate holds the interface both serve. The columns are those of the Python
//! helper's `PlanArrays.to_dataframe("wide")` (service/docs/INTERFACE.md, "Plans as CSV").

use redres_model::Plan;

/// One CSV column: its header (`name [unit]`) and its value at sample k.
type Column<'a> = (String, Box<dyn Fn(usize) -> f64 + 'a>);

/// The plan's per-sample columns, in order. Names are ASCII (`theta1`, `zeta1_dot`), units in
/// brackets; inputs of torques and currents are `theta1..theta3, zeta1..zeta3` (3RRR: the θ ones).
/// The Python helper's `PlanArrays.to_dataframe("wide")` has the same columns.
fn plan_columns(plan: &Plan) -> Vec<Column<'_>> {
    let mut cols: Vec<Column<'_>> = vec![("t [s]".into(), Box::new(|k| plan.t[k]))];
    fn three<'a>(cols: &mut Vec<Column<'a>>, heads: [String; 3], rows: &'a [[f64; 3]]) {
        for (i, h) in heads.into_iter().enumerate() {
            cols.push((h, Box::new(move |k| rows[k][i])));
        }
    }
    let pose = |suffix: &str, lin: &str, ang: &str| {
        [
            format!("x{suffix} [{lin}]"),
            format!("y{suffix} [{lin}]"),
            format!("alpha{suffix} [{ang}]"),
        ]
    };
    let chains = |base: &str, unit: &str| [1, 2, 3].map(|i| format!("{base}{i} [{unit}]"));
    let chains_d =
        |base: &str, d: &str, unit: &str| [1, 2, 3].map(|i| format!("{base}{i}{d} [{unit}]"));
    three(&mut cols, pose("", "m", "rad"), &plan.pose);
    three(&mut cols, pose("_dot", "m/s", "rad/s"), &plan.pose_dot);
    three(
        &mut cols,
        pose("_ddot", "m/s^2", "rad/s^2"),
        &plan.pose_ddot,
    );
    three(&mut cols, chains("theta", "rad"), &plan.theta);
    three(
        &mut cols,
        chains_d("theta", "_dot", "rad/s"),
        &plan.theta_dot,
    );
    three(
        &mut cols,
        chains_d("theta", "_ddot", "rad/s^2"),
        &plan.theta_ddot,
    );
    three(&mut cols, chains("zeta", "m"), &plan.zeta);
    three(&mut cols, chains_d("zeta", "_dot", "m/s"), &plan.zeta_dot);
    three(
        &mut cols,
        chains_d("zeta", "_ddot", "m/s^2"),
        &plan.zeta_ddot,
    );
    three(&mut cols, chains("beta", "rad"), &plan.beta);
    if let Some(r) = &plan.reference_zeta {
        three(&mut cols, chains("reference_zeta", "m"), r);
    }
    let n_inputs = plan.torque.width();
    for (what, unit, rows) in [
        ("torque", "N*m", &plan.torque),
        ("current", "A", &plan.current),
        ("current_rotor", "A", &plan.current_rotor),
    ] {
        for j in 0..n_inputs {
            cols.push((
                format!("{what}_{} [{unit}]", input_label(j)),
                Box::new(move |k| rows[k].get(j).copied().unwrap_or(f64::NAN)),
            ));
        }
    }
    let m = &plan.metrics;
    for (name, unit, v) in [
        ("phi1", "1", &m.phi1),
        ("phi2", "SI", &m.phi2),
        ("phi3", "1/m", &m.phi3),
        ("phi4", "1/m", &m.phi4),
        ("phi5", "SI", &m.phi5),
        ("cond_j", "1", &m.cond_j),
        ("det_a", "m^4", &m.det_a),
    ] {
        cols.push((
            format!("{name} [{unit}]"),
            Box::new(move |k| v.get(k).copied().unwrap_or(f64::NAN)),
        ));
    }
    cols
}

/// ASCII name of input j (0-based): theta1..theta3, zeta1..zeta3.
pub fn input_label(j: usize) -> String {
    if j < 3 {
        format!("theta{}", j + 1)
    } else {
        format!("zeta{}", j - 2)
    }
}

/// A number as CSV text: shortest round-trip form, empty where undefined (NaN), `inf`/`-inf`.
fn csv_number(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{v:?}")
    }
}

/// The plan as CSV: a header `sample,t [s],x [m],...` then one row per sample (N+1 rows).
/// Undefined values (an unreachable sample's angles) are empty fields.
pub fn plan_csv(plan: &Plan) -> String {
    let cols = plan_columns(plan);
    let mut out = String::from("sample");
    for (h, _) in &cols {
        out.push(',');
        out.push_str(h);
    }
    out.push('\n');
    for k in 0..plan.t.len() {
        out.push_str(&k.to_string());
        for (_, f) in &cols {
            out.push(',');
            out.push_str(&csv_number(f(k)));
        }
        out.push('\n');
    }
    out
}
