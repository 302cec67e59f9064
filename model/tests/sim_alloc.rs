//! SimRig::read and SimRig::write allocate nothing (counting global allocator).

mod common;

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn read_write_and_queries_allocate_nothing() {
    for name in ["rig1dof-vertical", "rig2dof-vertical"] {
        let mut rig = common::rig(name);
        rig.fidelity.modes_per_link = 3;
        let mut s = model::SimRig::new(&rig, 5).unwrap();
        let mut y = vec![0.0; s.measurements().len()];
        let u = vec![0.5; s.n_inputs()];
        let mut tips = vec![0.0; s.n_inputs()];
        counting_alloc::assert_installed();
        let (_, allocations) = counting_alloc::counted(|| {
            for k in 0..200 {
                s.read(&mut y);
                s.write(&u, 1e-3);
                s.tip_angles(&mut tips);
                if k == 100 {
                    s.set_payload(0.2);
                    s.set_disturbance(&[0.1, -0.1]);
                }
            }
            let _ = s.energy();
        });
        assert_eq!(
            allocations,
            0,
            "{name}: {allocations} allocations in the loop; the first at {}",
            counting_alloc::first_allocation()
        );
        assert!(s.time() > 0.19);
    }
}
