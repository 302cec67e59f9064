use model::arm::ArmModel;
use model::linalg::gen_sym_eig;
use nalgebra::DMatrix;

fn w2(rig: &model::Rig, th: &[f64], m: f64) -> f64 {
    let mut arm = ArmModel::new(rig).unwrap();
    arm.payload = m;
    let lin = model::linear::linearize_arm(rig, &arm, th).unwrap();
    let (n, nj) = (lin.mass.nrows(), rig.n_joints());
    let mq: DMatrix<f64> = lin.mass.view((nj, nj), (n - nj, n - nj)).into_owned();
    let kq: DMatrix<f64> = lin.stiffness.view((nj, nj), (n - nj, n - nj)).into_owned();
    gen_sym_eig(&mq, &kq).unwrap().0[0]
}

#[test]
fn scratch() {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    for f in ["rig1dof-vertical.toml", "rig2dof-vertical.toml"] {
        let rig = model::load_rig(&p.join(f)).unwrap();
        for t2 in if rig.n_joints() > 1 { vec![0.0, 0.5, 1.5] } else { vec![0.0] } {
            for m in [0.075, 0.15, 0.225] {
                let row: Vec<String> = [-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5]
                    .iter()
                    .map(|&t1| {
                        let th = if rig.n_joints() > 1 { vec![t1, t2] } else { vec![t1] };
                        format!("{:.2}", w2(&rig, &th, m))
                    })
                    .collect();
                eprintln!("{f} t2 {t2} m {m}: w2 over t1 -1.5..1.5: {}", row.join(" "));
            }
        }
    }
}
