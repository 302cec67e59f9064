//! The double hosting `model`'s simulated rig behind the C ABI: through the Comedi backend, the
//! analog inputs are the plant's sensors and the DAC drives its motor. Checked against a
//! SimRig run alongside with the same seed and the same (DAC-quantised) inputs: the backend
//! reads what the plant measures, to within half a code of the card's ADC.
#![cfg(feature = "comedi")]

mod comedi_common;

use std::path::{Path, PathBuf};

use comedi_common::*;
use rtd::io::Backend;
use rtd::io::comedi::{IoConfig, open};

fn rig_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/rig1dof-horizontal.toml")
}

#[test]
fn the_plant_behind_the_double_reads_like_the_simulated_rig() {
    let dt = 1e-3;
    let extra = format!(
        "[plant]\nrig = {:?}\ndt = {dt}\nseed = 7\n",
        rig_path().display().to_string()
    );
    let Some(_) = under_double(
        "the_plant_behind_the_double_reads_like_the_simulated_rig",
        &board(&extra),
    ) else {
        return;
    };
    let text = std::fs::read_to_string(rig_path()).expect("rig file");
    let io = IoConfig::from_rig_toml(&text, &rig_path()).expect("[io] of the rig");
    let mut b = open(Path::new("/dev/comedi0"), &io).expect("open");
    let rig = model::config::load_rig(&rig_path()).expect("rig");
    let mut sim = model::sim::SimRig::new(&rig, 7).expect("sim");
    assert_eq!(b.n_measurements(), sim.measurements().len());
    // The safe output at open wrote 0 V and so advanced the hosted plant by one period.
    sim.write(&[0.0], dt);
    let (mut y, mut y_sim) = (vec![0.0; 4], vec![0.0; 4]);
    let half_code = 0.5 * 20.0 / 65535.0;
    let mut moved = 0.0f64;
    for k in 0..400 {
        sim.read(&mut y_sim);
        if let Err(e) = b.read(&mut y) {
            panic!(
                "cycle {k}: {e:?}; the plant measured {y_sim:?}; ranges {:?}",
                sim.sensor_ranges()
            );
        }
        for (i, s) in io.inputs.iter().enumerate() {
            let tol = s.scale.abs() * half_code + 1e-9;
            assert!(
                (y[i] - y_sim[i]).abs() <= tol,
                "cycle {k} {}: {} vs {}",
                s.name,
                y[i],
                y_sim[i]
            );
        }
        moved = moved.max(y[0].abs());
        // A 1 V pulse for 0.1 s, then 0 V; the plant gets the 16-bit DAC's value of it.
        let u = if k < 100 { 1.0 } else { 0.0 };
        b.write(&[u]).expect("write");
        let code = ((u + 10.0) / 20.0 * 65535.0 + 0.5).floor();
        sim.write(&[code / 65535.0 * 20.0 - 10.0], dt);
    }
    assert!(
        moved > 1e-3,
        "the pulse moved the joint (pot read {moved} rad)"
    );
}
