use super::*;

fn values(n: usize, seed: u64) -> Vec<f32> {
    use rand::Rng;
    let mut rng = super::super::seeded_rng(seed);
    (0..n).map(|_| rng.gen_range(-1.0f32..1.0)).collect()
}

fn same_bits(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// The forward and backward products of both paths on one layer, on
/// a pool of `threads` threads: the implicit ones must give the
/// unfolded ones' bits (outputs, `g * act'(z)`, every chunk's weight
/// gradient, and the input gradient added to a non-zero start).
fn check_paths(layer: &Conv2d, batch: usize, threads: usize) {
    let what = format!(
        "{:?} {:?} batch {batch}, {threads} threads",
        layer.input, layer.spec
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let isa = layer.implicit_isa().expect("the implicit path applies");
        let x = values(batch * layer.in_dim(), 1);
        let jobs = layer.forward_jobs(batch).expect("forward jobs");
        // The padded copy a taped forward keeps (NaN where the jobs must
        // write), and each image padded alone.
        let len = layer.gather().batch_len(batch);
        let mut want = vec![0.0f32; len];
        if len > 0 {
            for (img, dst) in x
                .chunks_exact(layer.in_dim())
                .zip(want.chunks_exact_mut(len / batch))
            {
                layer.pad_image(img, dst);
            }
        }
        let forward = |act| {
            let mut z0 = vec![0.0f32; batch * layer.out_dim()];
            // NaN where the implicit forward must write (it is handed
            // unwritten values).
            use std::mem::MaybeUninit;
            let mut u1 = vec![MaybeUninit::new(f32::NAN); z0.len()];
            let mut u2 = u1.clone();
            let mut kept = vec![f32::NAN; len];
            layer.forward_unfolded(&x, batch, act, &mut z0);
            layer.forward_implicit(isa, &jobs, &x, act, &mut u1, None);
            layer.forward_implicit(isa, &jobs, &x, act, &mut u2, Some(&mut kept));
            // SAFETY: every value started as a NaN (and only f32s are written).
            let read = |u: &[MaybeUninit<f32>]| -> Vec<f32> {
                u.iter().map(|v| unsafe { v.assume_init() }).collect()
            };
            let (z1, z2) = (read(&u1), read(&u2));
            assert!(same_bits(&z0, &z1), "forward, {act:?}: {what}");
            assert!(
                same_bits(&z0, &z2),
                "forward keeping the copy, {act:?}: {what}"
            );
            assert!(same_bits(&kept, &want), "kept copy: {what}");
            z0
        };
        forward(Activation::Tanh);
        forward(Activation::Identity);
        let act = Activation::ReLU;
        let z0 = forward(act);
        assert!(z0.iter().any(|&v| v > 0.0) && z0.contains(&0.0));
        let g = values(z0.len(), 2);
        let gx = values(x.len(), 3);
        for (train, input_grad) in [(true, true), (true, false), (false, true)] {
            let plan = layer
                .backward_plan(isa, batch, train, input_grad)
                .unwrap_or_else(|| panic!("no backward plan: {what}"));
            let (mut g0, mut g1) = (g.clone(), g.clone());
            let (mut gx0, mut gx1) = (gx.clone(), gx.clone());
            let p0 = layer.backward_unfolded(
                &x,
                &z0,
                act,
                &mut g0,
                train,
                input_grad.then_some(&mut gx0[..]),
            );
            let p1 = layer.backward_implicit(
                &plan,
                &x,
                None,
                &z0,
                act,
                &mut g1,
                input_grad.then_some(&mut gx1[..]),
                None,
            );
            assert!(same_bits(&g0, &g1), "act': {what}");
            assert!(same_bits(&p0, &p1), "weight gradient: {what}");
            assert!(same_bits(&gx0, &gx1), "input gradient: {what}");
            // Reading the kept copy instead of padding again, and the bias
            // gradient as a job (added to a non-zero start).
            let (mut g2, mut gx2) = (g.clone(), gx.clone());
            let mut gb2 = values(layer.spec.out_channels, 4);
            let mut gb0 = gb2.clone();
            add_rows(&g0, &mut gb0);
            let p2 = layer.backward_implicit(
                &plan,
                &x,
                (len > 0).then_some(&want[..]),
                &z0,
                act,
                &mut g2,
                input_grad.then_some(&mut gx2[..]),
                train.then_some(&mut gb2[..]),
            );
            if train {
                assert!(same_bits(&gb0, &gb2), "bias gradient: {what}");
            }
            assert!(same_bits(&g0, &g2), "act', kept copy: {what}");
            assert!(same_bits(&p0, &p2), "weight gradient, kept copy: {what}");
            assert!(same_bits(&gx0, &gx2), "input gradient, kept copy: {what}");
            assert_eq!(p0.is_empty(), !train);
            assert_eq!(gx0 != gx, input_grad);
        }
    });
}

fn layer(c: usize, h: usize, w: usize, layout: ImageLayout, spec: Conv2dSpec) -> Conv2d {
    let input = ImageShape::new(c, h, w, layout).unwrap();
    let dev = Cpu::default();
    let mut rng = super::super::seeded_rng(7);
    Conv2d::new(&dev, input, spec, Init::default(), &mut rng).unwrap()
}

/// The agents' layers (XuanCe's CarRacing encoder at batch 32, the
/// Atari encoders of SB3 and XuanCe at a batch of several chunks) and
/// small and odd batches, on 1, 2 and 3 threads.
#[test]
fn implicit_products_give_the_unfolded_bits_on_the_agents_layers() {
    if Isa::Avx2.available() && !kernel::depth_blocks_hold() {
        eprintln!("gemm does not sum in the expected blocks on this CPU: nothing to compare");
        return;
    }
    use ImageLayout::{Chw, Hwc};
    let s = Conv2dSpec::new;
    let cases = [
        (
            layer(3, 96, 96, Hwc, s(16, 8, 4).padding(2)),
            vec![32, 1, 3],
        ),
        (layer(16, 24, 24, Hwc, s(16, 4, 2).padding(1)), vec![32, 1]),
        (layer(16, 12, 12, Hwc, s(32, 3, 1).padding(1)), vec![32, 5]),
        (layer(4, 84, 84, Chw, s(32, 8, 4)), vec![23, 1, 2]),
        (layer(32, 20, 20, Hwc, s(64, 4, 2)), vec![27, 1]),
        (layer(64, 9, 9, Hwc, s(64, 3, 1)), vec![40, 1, 2, 3]),
        (layer(4, 84, 84, Chw, s(32, 8, 4).padding(2)), vec![11]),
        (layer(32, 21, 21, Hwc, s(64, 4, 2).padding(1)), vec![26]),
        (layer(64, 10, 10, Hwc, s(64, 3, 1).padding(1)), vec![38, 1]),
    ];
    for (layer, batches) in &cases {
        for &batch in batches {
            for threads in [1, 2, 3] {
                check_paths(layer, batch, threads);
            }
        }
    }
}

/// Odd geometries: channels-first inputs with and without padding, a
/// single channel, filters of 3 and 5 vectors, an output of a few
/// positions, a depth above 512 with a lone image per chunk.
#[test]
fn implicit_products_give_the_unfolded_bits_on_odd_layers() {
    if Isa::Avx2.available() && !kernel::depth_blocks_hold() {
        return;
    }
    use ImageLayout::{Chw, Hwc};
    let s = Conv2dSpec::new;
    let cases = [
        (layer(5, 13, 9, Chw, s(16, 3, 2).padding(1)), 3),
        (layer(1, 7, 8, Chw, s(32, 2, 1).padding(1)), 1),
        (layer(3, 11, 6, Hwc, s(48, 5, 3).padding(2)), 2),
        (layer(2, 8, 8, Hwc, s(80, 3, 1)), 1),
        (layer(3, 10, 10, Hwc, s(8, 3, 1)), 2),
        (layer(70, 6, 5, Chw, s(16, 3, 1).padding(2)), 3),
    ];
    for (layer, batch) in &cases {
        for threads in [1, 2] {
            check_paths(layer, *batch, threads);
        }
    }
}
