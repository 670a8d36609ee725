//! Convolutions, adaptive max-pooling and the CNN encoder: each
//! op's values and gradients against a direct loop implementation in f64
//! that uses PyTorch's conventions (weight `(out, c, ky, kx)`, zero padding,
//! `AdaptiveMaxPool2d`'s bins), and against central finite differences of
//! the op itself; over random geometries (proptest), both input layouts,
//! and a batch large enough to be unfolded in several chunks.

use dfdx::prelude::*;
use proptest::prelude::*;

use hirl::nn::{
    self, Activation, AdaptiveMaxPool2d, Cnn, CnnSpec, Conv2d, Conv2dSpec, Exportable, HasParams,
    ImageLayout, ImageShape, Init, InputGrad, Weights, COL_CHUNK, T2,
};

/// Values of a batch of images as a plain `(batch, len)` slice, drawn from
/// a fixed stream.
fn values(n: usize, seed: u64) -> Vec<f32> {
    use rand::Rng;
    let mut rng = nn::seeded_rng(seed);
    (0..n).map(|_| rng.gen_range(-1.0f32..1.0)).collect()
}

/// Every tap of a convolution by direct loops, in PyTorch's conventions:
/// `f(z, w, x)` for each image `n`, output `(oy, ox, o)`, input channel `c`
/// and kernel offset `(ky, kx)` that lies inside the image (zero padding),
/// with `z` the index of the output value (channels-last, batch-major), `w`
/// of the weight `[o, c, ky, kx]` and `x` of the input value.
fn for_each_tap(
    batch: usize,
    input: ImageShape,
    spec: Conv2dSpec,
    mut f: impl FnMut(usize, usize, usize),
) -> ImageShape {
    let out = spec.output_shape(&input).unwrap();
    let (k, s, p) = (spec.kernel, spec.stride, spec.padding as isize);
    for n in 0..batch {
        for oy in 0..out.height {
            for ox in 0..out.width {
                for o in 0..out.channels {
                    let z = n * out.len() + (oy * out.width + ox) * out.channels + o;
                    for c in 0..input.channels {
                        for ky in 0..k {
                            for kx in 0..k {
                                let iy = (oy * s + ky) as isize - p;
                                let ix = (ox * s + kx) as isize - p;
                                if iy < 0
                                    || ix < 0
                                    || iy >= input.height as isize
                                    || ix >= input.width as isize
                                {
                                    continue;
                                }
                                let w = ((o * input.channels + c) * k + ky) * k + kx;
                                let x = n * input.len() + input.index(c, iy as usize, ix as usize);
                                f(z, w, x);
                            }
                        }
                    }
                }
            }
        }
    }
    out
}

/// Direct loops: `z[n, oy, ox, o] = b[o] + sum_{c, ky, kx} w[o, c, ky, kx]
/// x[n, c, oy s + ky - p, ox s + kx - p]` (zero outside the image).
fn conv_reference(
    x: &[f32],
    batch: usize,
    input: ImageShape,
    spec: Conv2dSpec,
    w_torch: &[f32],
    b: &[f32],
) -> (Vec<f64>, ImageShape) {
    let out = spec.output_shape(&input).unwrap();
    let mut z: Vec<f64> = (0..batch * out.len())
        .map(|i| b[i % out.channels] as f64)
        .collect();
    for_each_tap(batch, input, spec, |zi, wi, xi| {
        z[zi] += w_torch[wi] as f64 * x[xi] as f64;
    });
    (z, out)
}

/// Direct loops for the gradients of `L = sum(G * z)` (identity
/// activation): `dw[o, c, ky, kx] = sum G[n, oy, ox, o] x[n, c, iy, ix]`,
/// `db[o] = sum G[.., o]`, `dx[n, c, iy, ix] = sum G w`.
fn conv_reference_grads(
    x: &[f32],
    batch: usize,
    input: ImageShape,
    spec: Conv2dSpec,
    w_torch: &[f32],
    g: &[f32],
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let out = spec.output_shape(&input).unwrap();
    let mut dw = vec![0.0f64; w_torch.len()];
    let mut db = vec![0.0f64; out.channels];
    let mut dx = vec![0.0f64; x.len()];
    for (i, &gv) in g.iter().enumerate() {
        db[i % out.channels] += gv as f64;
    }
    for_each_tap(batch, input, spec, |zi, wi, xi| {
        dw[wi] += g[zi] as f64 * x[xi] as f64;
        dx[xi] += g[zi] as f64 * w_torch[wi] as f64;
    });
    (dw, db, dx)
}

fn close(what: &str, got: &[f32], want: &[f64], tol: f64) -> std::result::Result<(), String> {
    if got.len() != want.len() {
        return Err(format!("{what}: length {} vs {}", got.len(), want.len()));
    }
    for (i, (&g, &w)) in got.iter().zip(want).enumerate() {
        if (g as f64 - w).abs() > tol * (1.0 + w.abs()) {
            return Err(format!("{what}[{i}]: layer {g} vs direct loops {w}"));
        }
    }
    Ok(())
}

/// Forward values, the taped forward, and all three gradients of one
/// conv layer against the direct loops.
fn check_conv(
    input: ImageShape,
    spec: Conv2dSpec,
    batch: usize,
    seed: u64,
) -> std::result::Result<(), String> {
    let dev = Cpu::default();
    let layer = Conv2d::new(
        &dev,
        input,
        spec,
        Init::TorchDefault,
        &mut nn::seeded_rng(seed),
    )
    .map_err(|e| e.to_string())?;
    let x = values(batch * input.len(), seed + 1);
    let w_torch = layer.weight_torch_order();
    let b = layer.bias().as_vec();
    let (want, out) = conv_reference(&x, batch, input, spec, &w_torch, &b);
    let plain = layer
        .forward_values(&x, batch, Activation::Identity)
        .unwrap();
    close("forward_values", &plain, &want, 1e-5)?;

    let g = values(batch * out.len(), seed + 2);
    let xt = dev.tensor_from_vec(x.clone(), (batch, input.len()));
    let gt = dev.tensor_from_vec(g.clone(), (batch, out.len()));
    let z = layer
        .forward_with(
            xt.leaky_trace(),
            Activation::Identity,
            Weights::Train,
            InputGrad::Needed,
        )
        .unwrap();
    if z.as_vec() != plain {
        return Err("taped forward differs from forward_values".into());
    }
    let grads = (z * gt).sum().backward();
    let (dw, db, dx) = conv_reference_grads(&x, batch, input, spec, &w_torch, &g);
    // In PyTorch's order by the layout function the forward check above
    // pins (through `weight_torch_order`).
    let gw = nn::conv_weight_to_torch(
        &grads.get(layer.weight()).as_vec(),
        spec.kernel,
        input.channels,
        spec.out_channels,
    );
    close("weight grad", &gw, &dw, 1e-4)?;
    close("bias grad", &grads.get(layer.bias()).as_vec(), &db, 1e-4)?;
    close("input grad", &grads.get(&xt).as_vec(), &dx, 1e-4)
}

fn layout() -> impl Strategy<Value = ImageLayout> {
    prop_oneof![Just(ImageLayout::Hwc), Just(ImageLayout::Chw)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any geometry: channels, sides, kernel, stride, padding, filters,
    /// batch and layout.
    #[test]
    fn conv_matches_direct_loops(
        c in 1usize..4, h in 1usize..12, w in 1usize..12, k in 1usize..6,
        s in 1usize..4, p_frac in 0.0f64..1.0, o in 1usize..5, batch in 1usize..4,
        lay in layout(), seed in 0u64..1000,
    ) {
        let p = (p_frac * k as f64) as usize % k;
        prop_assume!(h + 2 * p >= k && w + 2 * p >= k);
        let input = ImageShape::new(c, h, w, lay).unwrap();
        let spec = Conv2dSpec::new(o, k, s).padding(p);
        prop_assert_eq!(check_conv(input, spec, batch, seed), Ok(()));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Any geometry with filters that fill 8- or 16-lane vectors (the
    /// implicit products' path on CPUs with AVX2 or AVX-512), channels up
    /// to 20.
    #[test]
    fn conv_with_vector_filters_matches_direct_loops(
        c in 1usize..20, h in 1usize..14, w in 1usize..14, k in 1usize..6,
        s in 1usize..4, p_frac in 0.0f64..1.0, o in prop_oneof![Just(8usize), Just(16), Just(32), Just(48)],
        batch in 1usize..5, lay in layout(), seed in 0u64..1000,
    ) {
        let p = (p_frac * k as f64) as usize % k;
        prop_assume!(h + 2 * p >= k && w + 2 * p >= k);
        let input = ImageShape::new(c, h, w, lay).unwrap();
        let spec = Conv2dSpec::new(o, k, s).padding(p);
        prop_assert_eq!(check_conv(input, spec, batch, seed), Ok(()));
    }
}

/// Every layer of the agents' encoders (XuanCe's CarRacing `Basic_CNN` at
/// its batch of 32, SB3's NatureCNN and XuanCe's AC_CNN_Atari at a batch
/// of several chunks, both not a multiple of the threads) and batches of
/// one and three images, against the direct loops.
#[test]
fn agent_layers_match_direct_loops() {
    let hwc = |c, h, w| ImageShape::new(c, h, w, ImageLayout::Hwc).unwrap();
    let atari = ImageShape::new(4, 84, 84, ImageLayout::Chw).unwrap();
    let s = Conv2dSpec::new;
    let cases = [
        (hwc(3, 96, 96), s(16, 8, 4).padding(2), [32, 1]),
        (hwc(16, 24, 24), s(16, 4, 2).padding(1), [32, 3]),
        (hwc(16, 12, 12), s(32, 3, 1).padding(1), [32, 1]),
        (atari, s(32, 8, 4), [13, 1]),
        (hwc(32, 20, 20), s(64, 4, 2), [27, 1]),
        (hwc(64, 9, 9), s(64, 3, 1), [39, 3]),
        (atari, s(32, 8, 4).padding(2), [11, 3]),
        (hwc(32, 21, 21), s(64, 4, 2).padding(1), [27, 1]),
        (hwc(64, 10, 10), s(64, 3, 1).padding(1), [39, 1]),
    ];
    for (input, spec, batches) in cases {
        for batch in batches {
            check_conv(input, spec, batch, 3)
                .unwrap_or_else(|e| panic!("{input:?} {spec:?} batch {batch}: {e}"));
        }
    }
}

/// XuanCe's two first layers (Atari: 4x84x84 stacked frames, 32 filters
/// 8x8 stride 4; CarRacing: 96x96 RGB, 16 filters 8x8 stride 4 padding 2)
/// on batches whose unfolding takes several chunks.
#[test]
fn paper_first_layers_match_direct_loops_across_chunks() {
    let atari = ImageShape::new(4, 84, 84, ImageLayout::Chw).unwrap();
    let car = ImageShape::new(3, 96, 96, ImageLayout::Hwc).unwrap();
    for (input, spec) in [
        (atari, Conv2dSpec::new(32, 8, 4)),
        (car, Conv2dSpec::new(16, 8, 4).padding(2)),
    ] {
        let out = spec.output_shape(&input).unwrap();
        let per_image = out.height * out.width * spec.kernel * spec.kernel * input.channels;
        let batch = COL_CHUNK / per_image + 3;
        assert!(batch > COL_CHUNK / per_image, "needs two chunks");
        check_conv(input, spec, batch, 7).unwrap();
    }
}

/// Central finite differences of `L = sum(G * tanh(conv(x)))` through the
/// layer itself (f32, so a loose tolerance): for sampled weights, biases
/// and inputs, the analytic gradient matches.
#[test]
fn conv_gradients_match_finite_differences() {
    let dev = Cpu::default();
    let input = ImageShape::new(2, 7, 6, ImageLayout::Chw).unwrap();
    let spec = Conv2dSpec::new(3, 3, 2).padding(1);
    let mut layer = Conv2d::new(
        &dev,
        input,
        spec,
        Init::TorchDefault,
        &mut nn::seeded_rng(5),
    )
    .unwrap();
    let batch = 2;
    let x = values(batch * input.len(), 6);
    let g = values(batch * layer.out_dim(), 8);
    let loss = |layer: &Conv2d, x: &[f32]| -> f64 {
        let z = layer.forward_values(x, batch, Activation::Tanh).unwrap();
        z.iter().zip(&g).map(|(&a, &b)| a as f64 * b as f64).sum()
    };
    let xt = dev.tensor_from_vec(x.clone(), (batch, input.len()));
    let gt = dev.tensor_from_vec(g.clone(), (batch, layer.out_dim()));
    let z = layer
        .forward_with(
            xt.leaky_trace(),
            Activation::Tanh,
            Weights::Train,
            InputGrad::Needed,
        )
        .unwrap();
    let grads = (z * gt).sum().backward();
    let gw = grads.get(layer.weight()).as_vec();
    let gb = grads.get(layer.bias()).as_vec();
    let gx = grads.get(&xt).as_vec();
    let eps = 1e-2f32;
    let check = |what: &str, analytic: f32, plus: f64, minus: f64| {
        let fd = (plus - minus) / (2.0 * eps as f64);
        assert!(
            (analytic as f64 - fd).abs() <= 2e-2 * (1.0 + fd.abs()),
            "{what}: analytic {analytic} vs finite difference {fd}"
        );
    };
    for i in (0..x.len()).step_by(5) {
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[i] += eps;
        xm[i] -= eps;
        check("input", gx[i], loss(&layer, &xp), loss(&layer, &xm));
    }
    let w0 = layer.weight().as_vec();
    let b0 = layer.bias().as_vec();
    for (param, n, analytic) in [(0usize, w0.len(), &gw), (1, b0.len(), &gb)] {
        for i in (0..n).step_by(3) {
            let mut f = [0.0f64; 2];
            for (j, d) in [eps, -eps].into_iter().enumerate() {
                let mut ps = layer.params_mut();
                let mut v = if param == 0 { w0.clone() } else { b0.clone() };
                v[i] += d;
                ps[param].copy_from(&v);
                drop(ps);
                f[j] = loss(&layer, &x);
            }
            let mut ps = layer.params_mut();
            ps[param].copy_from(if param == 0 { &w0 } else { &b0 });
            drop(ps);
            check(
                if param == 0 { "weight" } else { "bias" },
                analytic[i],
                f[0],
                f[1],
            );
        }
    }
}

/// Frozen weights give the same input gradient and no weight gradient; a
/// skipped input gradient leaves the input without one and the weight
/// gradient unchanged.
#[test]
fn frozen_weights_and_skipped_input_gradient() {
    let dev = Cpu::default();
    let input = ImageShape::new(3, 9, 9, ImageLayout::Hwc).unwrap();
    let layer = Conv2d::new(
        &dev,
        input,
        Conv2dSpec::new(4, 3, 2),
        Init::Orthogonal { gain: 2f32.sqrt() },
        &mut nn::seeded_rng(1),
    )
    .unwrap();
    let x = values(2 * input.len(), 2);
    // A parameter or input the backward pass did not touch has no entry,
    // which reads as zeros (`ParamRef::grad` allocates them).
    let run = |weights, input_grad| {
        let xt = dev.tensor_from_vec(x.clone(), (2, input.len()));
        let z = layer
            .forward_with(xt.leaky_trace(), Activation::ReLU, weights, input_grad)
            .unwrap();
        let mut grads = z.square().sum().backward();
        let gw = layer.params()[0].grad(&mut grads).unwrap().to_vec();
        let gx = grads.get_or_alloc_mut(&xt).unwrap().to_vec();
        (gw, gx)
    };
    let nonzero = |v: &[f32]| v.iter().any(|&a| a != 0.0);
    let (gw_train, gx_train) = run(Weights::Train, InputGrad::Needed);
    let (gw_frozen, gx_frozen) = run(Weights::Frozen, InputGrad::Needed);
    let (gw_skip, gx_skip) = run(Weights::Train, InputGrad::Skipped);
    assert!(nonzero(&gw_train) && nonzero(&gx_train));
    assert!(!nonzero(&gw_frozen), "frozen weights got a gradient");
    assert_eq!(gx_frozen, gx_train);
    assert_eq!(gw_skip, gw_train);
    assert!(!nonzero(&gx_skip), "a skipped input got a gradient");
}

/// Bad geometries are refused with the offending size named.
#[test]
fn bad_geometries_are_errors() {
    let img = ImageShape::new(1, 5, 5, ImageLayout::Hwc).unwrap();
    for (spec, what) in [
        (Conv2dSpec::new(0, 3, 1), "out_channels"),
        (Conv2dSpec::new(1, 0, 1), "kernel"),
        (Conv2dSpec::new(1, 3, 0), "stride"),
        (Conv2dSpec::new(1, 3, 1).padding(3), "padding"),
        (Conv2dSpec::new(1, 6, 1), "side"),
    ] {
        let err = spec.output_shape(&img).unwrap_err().to_string();
        assert!(err.contains(what), "{err} should name {what}");
    }
    assert!(ImageShape::new(0, 5, 5, ImageLayout::Chw).is_err());
    assert!(AdaptiveMaxPool2d::new(img, 6, 1).is_err());
    assert!(AdaptiveMaxPool2d::new(img, 1, 0).is_err());
    assert!(CnnSpec::new(&[16, 32], &[8], &[4, 2], &[0, 0]).is_err());
}

/// Direct loops of PyTorch's adaptive max-pool (bins `[floor(i n / o),
/// ceil((i + 1) n / o))`): values, and the offset of each bin's maximum.
fn pool_reference(x: &[f32], input: ImageShape, oh: usize, ow: usize) -> (Vec<f64>, Vec<usize>) {
    let (mut v, mut at) = (Vec::new(), Vec::new());
    for oy in 0..oh {
        let (y0, y1) = (
            oy * input.height / oh,
            ((oy + 1) * input.height).div_ceil(oh),
        );
        for ox in 0..ow {
            let (x0, x1) = (ox * input.width / ow, ((ox + 1) * input.width).div_ceil(ow));
            for c in 0..input.channels {
                let mut best = (f32::NEG_INFINITY, 0);
                for y in y0..y1 {
                    for xx in x0..x1 {
                        let i = input.index(c, y, xx);
                        if x[i] > best.0 {
                            best = (x[i], i);
                        }
                    }
                }
                v.push(best.0 as f64);
                at.push(best.1);
            }
        }
    }
    (v, at)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Values and gradients (each output's gradient lands on its maximum,
    /// summed where bins overlap) for any sizes, divisible or not.
    #[test]
    fn adaptive_max_pool_matches_direct_loops(
        c in 1usize..4, h in 1usize..10, w in 1usize..10, oh_f in 0.0f64..1.0,
        ow_f in 0.0f64..1.0, lay in layout(), seed in 0u64..1000,
    ) {
        let (oh, ow) = (1 + (oh_f * h as f64) as usize % h, 1 + (ow_f * w as f64) as usize % w);
        let input = ImageShape::new(c, h, w, lay).unwrap();
        let pool = AdaptiveMaxPool2d::new(input, oh, ow).unwrap();
        let x = values(input.len(), seed);
        let (want, at) = pool_reference(&x, input, oh, ow);
        let (got, _) = pool.forward_values(&x, 1).unwrap();
        prop_assert_eq!(close("pool", &got, &want, 0.0), Ok(()));

        let dev = Cpu::default();
        let g = values(want.len(), seed + 1);
        let xt = dev.tensor_from_vec(x.clone(), (1, input.len()));
        let z = pool.forward(xt.leaky_trace()).unwrap();
        let grads = (z * dev.tensor_from_vec(g.clone(), (1, want.len()))).sum().backward();
        let mut dx = vec![0.0f64; x.len()];
        for (&i, &gv) in at.iter().zip(&g) {
            dx[i] += gv as f64;
        }
        prop_assert_eq!(close("pool grad", &grads.get(&xt).as_vec(), &dx, 1e-6), Ok(()));
    }
}

/// XuanCe's CarRacing encoder (filters [16, 16, 32], kernels [8, 4, 3],
/// strides [4, 2, 1], padding (k - s) / 2, max-pool to 1x1) and Atari
/// encoder shapes; the taped and tape-free passes give the same bits, and
/// finite differences of the whole encoder match its first layer's weight
/// gradient (which flows back through the pool and two conv layers).
#[test]
fn cnn_encoder_shapes_bits_and_end_to_end_gradient() {
    let dev = Cpu::default();
    let car = ImageShape::new(3, 96, 96, ImageLayout::Hwc).unwrap();
    let spec = CnnSpec::new(&[16, 16, 32], &[8, 4, 3], &[4, 2, 1], &[2, 1, 1])
        .unwrap()
        .pool(1, 1);
    let cnn = Cnn::new(&dev, car, &spec, &mut nn::seeded_rng(0)).unwrap();
    assert_eq!(cnn.out_dim(), 32);
    let shapes: Vec<_> = cnn.convs.iter().map(|c| c.output_shape()).collect();
    let sides: Vec<_> = shapes
        .iter()
        .map(|s| (s.height, s.width, s.channels))
        .collect();
    assert_eq!(sides, [(24, 24, 16), (12, 12, 16), (12, 12, 32)]);
    let atari = ImageShape::new(4, 84, 84, ImageLayout::Chw).unwrap();
    let spec_a = CnnSpec::new(&[32, 64, 64], &[8, 4, 3], &[4, 2, 1], &[0, 0, 0]).unwrap();
    let cnn_a = Cnn::new(&dev, atari, &spec_a, &mut nn::seeded_rng(0)).unwrap();
    assert_eq!(cnn_a.out_dim(), 7 * 7 * 64, "Nature-CNN's 3136 features");

    let x = values(2 * car.len(), 3);
    let xt: T2 = dev.tensor_from_vec(x.clone(), (2, car.len()));
    let plain = cnn.forward_slice(&x, 2).unwrap();
    assert_eq!(cnn.forward(xt.clone()).unwrap().as_vec(), plain);

    let small = ImageShape::new(2, 12, 11, ImageLayout::Chw).unwrap();
    let spec_s = CnnSpec::new(&[3, 4], &[3, 2], &[2, 1], &[1, 0])
        .unwrap()
        .activation(Activation::Tanh)
        .init(Init::TorchDefault)
        .pool(2, 1);
    let mut net = Cnn::new(&dev, small, &spec_s, &mut nn::seeded_rng(9)).unwrap();
    let x = values(3 * small.len(), 4);
    let xt: T2 = dev.tensor_from_vec(x.clone(), (3, small.len()));
    let grads = net
        .forward(xt.leaky_trace())
        .unwrap()
        .square()
        .sum()
        .backward();
    let gw = grads.get(net.convs[0].weight()).as_vec();
    let loss = |net: &Cnn| -> f64 {
        let z = net.forward_slice(&x, 3).unwrap();
        z.iter().map(|&v| (v as f64).powi(2)).sum()
    };
    let w0 = net.convs[0].weight().as_vec();
    // A small step: the max-pool's argmax switches for a step of 3e-3 at
    // some weights of this fixed draw (a kink, not a wrong gradient).
    let eps = 1e-3f32;
    for i in (0..w0.len()).step_by(4) {
        let mut f = [0.0f64; 2];
        for (j, d) in [eps, -eps].into_iter().enumerate() {
            let mut w = w0.clone();
            w[i] += d;
            net.params_mut()[0].copy_from(&w);
            f[j] = loss(&net);
        }
        net.params_mut()[0].copy_from(&w0);
        let fd = (f[0] - f[1]) / (2.0 * eps as f64);
        assert!(
            (gw[i] as f64 - fd).abs() <= 3e-2 * (1.0 + fd.abs()),
            "first-layer weight {i}: analytic {} vs finite difference {fd}",
            gw[i]
        );
    }
}

/// The encoder's single tape op (layers passing plain values) is the chain
/// of its layers' own ops, bit for bit: outputs and every weight and bias
/// gradient, on an Atari-sized batch that each layer unfolds in several
/// chunks, with the input scale, a pool, frozen weights and a second
/// consumer of the features.
#[test]
fn cnn_single_op_is_its_layers_chained_bit_for_bit() {
    let dev = Cpu::default();
    let cases = [
        (
            ImageShape::new(4, 84, 84, ImageLayout::Chw).unwrap(),
            CnnSpec::new(&[32, 64, 64], &[8, 4, 3], &[4, 2, 1], &[2, 1, 1]).unwrap(),
            40,
        ),
        (
            ImageShape::new(3, 96, 96, ImageLayout::Hwc).unwrap(),
            CnnSpec::new(&[16, 16, 32], &[8, 4, 3], &[4, 2, 1], &[2, 1, 1])
                .unwrap()
                .pool(1, 1),
            70,
        ),
    ];
    for (input, spec, batch) in cases {
        let spec = spec.input_scale(1.0 / 255.0);
        let cnn = Cnn::new(&dev, input, &spec, &mut nn::seeded_rng(11)).unwrap();
        assert!(
            batch
                * cnn.convs[0].output_shape().height.pow(2)
                * cnn.convs[0].spec().kernel.pow(2)
                * input.channels
                > 2 * COL_CHUNK,
            "the first layer unfolds in several chunks"
        );
        let x: Vec<f32> = values(batch * input.len(), 5)
            .iter()
            .map(|v| ((v + 1.0) * 127.5).floor())
            .collect();
        let xt: T2 = dev.tensor_from_vec(x.clone(), (batch, input.len()));
        let d = cnn.out_dim();
        let head: T2 = dev.tensor_from_vec(values(batch * d, 6), (batch, d));
        // A loss that reads the features twice (two consumers, as the
        // actor and critic heads do).
        let loss = |f: T2<OwnedTape<f32, Cpu>>| {
            let g = f.with_empty_tape().square().mean();
            (f * head.clone()).sum() + g
        };
        // The same layers as stand-alone ops with the encoder's weights.
        let mut layers = Vec::new();
        let mut shape = input;
        for (i, c) in cnn.convs.iter().enumerate() {
            let mut l = Conv2d::new(
                &dev,
                shape,
                c.spec(),
                Init::default(),
                &mut nn::seeded_rng(i as u64),
            )
            .unwrap();
            for (to, from) in l.params_mut().iter_mut().zip(c.params()) {
                to.copy_from(&from.to_vec());
            }
            shape = l.output_shape();
            layers.push(l);
        }
        for weights in [Weights::Train, Weights::Frozen] {
            let fused = cnn.forward_with(xt.leaky_trace(), weights).unwrap();
            // The rows read in place (no input tensor): the same bits.
            let in_place = (weights == Weights::Train).then(|| {
                let z = cnn
                    .forward_rows(&dev, &x, batch, OwnedTape::default())
                    .unwrap();
                assert_eq!(z.as_vec(), fused.as_vec(), "rows in place: outputs");
                loss(z).backward()
            });
            let mut h = (xt.clone() * cnn.input_scale()).leaky_trace();
            for (i, layer) in layers.iter().enumerate() {
                let ig = if i == 0 {
                    InputGrad::Skipped
                } else {
                    InputGrad::Needed
                };
                h = layer.forward_with(h, cnn.activation, weights, ig).unwrap();
            }
            let chained = match &cnn.pool {
                Some(p) => p.forward(h).unwrap(),
                None => h,
            };
            assert_eq!(fused.as_vec(), chained.as_vec(), "outputs ({weights:?})");
            let (g1, g2) = (loss(fused).backward(), loss(chained).backward());
            if weights == Weights::Frozen {
                continue; // no gradient entries at all (the input gets none)
            }
            for (layer, alone) in cnn.convs.iter().zip(&layers) {
                let (a, b) = (
                    g1.get(layer.weight()).as_vec(),
                    g2.get(alone.weight()).as_vec(),
                );
                assert_eq!(a, b, "weight gradient");
                assert!(a.iter().any(|&v| v != 0.0), "a weight gradient");
                let (a, b) = (g1.get(layer.bias()).as_vec(), g2.get(alone.bias()).as_vec());
                assert_eq!(a, b, "bias gradient");
                let g3 = in_place.as_ref().expect("taped with trained weights");
                assert_eq!(
                    g3.get(layer.weight()).as_vec(),
                    g1.get(layer.weight()).as_vec()
                );
                assert_eq!(g3.get(layer.bias()).as_vec(), g1.get(layer.bias()).as_vec());
            }
            let untaped = cnn.forward_rows(&dev, &x, batch, NoneTape).unwrap();
            assert_eq!(untaped.as_vec(), cnn.forward_slice(&x, batch).unwrap());
            let short = cnn.forward_rows(&dev, &x[1..], batch, NoneTape);
            assert!(short.is_err(), "rows of the wrong length accepted");
        }
    }
}

/// A layer with an input scale on raw pixels is the unscaled layer on the
/// scaled values, bit for bit: outputs, weight and bias gradients, and the
/// input gradient (that of `x * s` followed by the unscaled layer), on the
/// paper's first layers (padded channels-last, unpadded channels-first),
/// an unpadded channels-last layer (which copies only to scale) and one
/// whose filters take the unfolded path; a scale must be finite and > 0.
#[test]
fn a_scaled_conv_layer_is_the_layer_on_scaled_values_bit_for_bit() {
    let dev = Cpu::default();
    let s = 1.0f32 / 255.0;
    let cases = [
        (
            ImageShape::new(3, 96, 96, ImageLayout::Hwc).unwrap(),
            Conv2dSpec::new(16, 8, 4).padding(2),
        ),
        (
            ImageShape::new(4, 84, 84, ImageLayout::Chw).unwrap(),
            Conv2dSpec::new(32, 8, 4),
        ),
        (
            ImageShape::new(3, 20, 20, ImageLayout::Hwc).unwrap(),
            Conv2dSpec::new(16, 3, 1),
        ),
        (
            ImageShape::new(2, 11, 9, ImageLayout::Chw).unwrap(),
            Conv2dSpec::new(7, 3, 2).padding(1),
        ),
    ];
    for (input, spec) in cases {
        let plain =
            Conv2d::new(&dev, input, spec, Init::default(), &mut nn::seeded_rng(4)).unwrap();
        let scaled = plain.clone().with_input_scale(s).unwrap();
        for batch in [1, 5] {
            let x: Vec<f32> = values(batch * input.len(), 9)
                .iter()
                .map(|v| ((v + 1.0) * 127.5).floor())
                .collect();
            let xt: T2 = dev.tensor_from_vec(x.clone(), (batch, input.len()));
            let d = plain.out_dim();
            let head: T2 = dev.tensor_from_vec(values(batch * d, 10), (batch, d));
            let act = Activation::ReLU;
            let a = scaled
                .forward_with(xt.leaky_trace(), act, Weights::Train, InputGrad::Needed)
                .unwrap();
            let b = plain
                .forward_with(xt.leaky_trace() * s, act, Weights::Train, InputGrad::Needed)
                .unwrap();
            let what = format!("{input:?} {spec:?} batch {batch}");
            assert_eq!(a.as_vec(), b.as_vec(), "outputs: {what}");
            assert!(a.as_vec().iter().any(|&v| v > 0.0), "outputs: {what}");
            let untaped = scaled.forward_values(&x, batch, act).unwrap();
            assert_eq!(untaped, a.as_vec(), "untaped outputs: {what}");
            let (ga, gb) = (
                (a * head.clone()).sum().backward(),
                (b * head.clone()).sum().backward(),
            );
            for (p, q) in [
                (ga.get(scaled.weight()), gb.get(plain.weight())),
                (ga.get(&xt), gb.get(&xt)),
            ] {
                let (p, q) = (p.as_vec(), q.as_vec());
                assert!(p.iter().any(|&v| v != 0.0), "a gradient: {what}");
                assert!(
                    p.iter().zip(&q).all(|(u, v)| u.to_bits() == v.to_bits()),
                    "gradients: {what}"
                );
            }
            assert_eq!(
                ga.get(scaled.bias()).as_vec(),
                gb.get(plain.bias()).as_vec(),
                "bias gradient: {what}"
            );
        }
    }
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let (input, spec) = cases[0];
        let layer =
            Conv2d::new(&dev, input, spec, Init::default(), &mut nn::seeded_rng(4)).unwrap();
        assert!(layer.with_input_scale(bad).is_err(), "input scale {bad}");
    }
}

/// A conv layer's forward values do not depend on how the batch is cut
/// into chunks (forward passes cut small batches finer, to use every
/// thread): a batch gives, bit for bit, its images' values one at a time,
/// on the paper's first layers and an odd geometry.
#[test]
fn conv_forward_bits_do_not_depend_on_the_batch_cut() {
    let dev = Cpu::default();
    let cases = [
        (
            ImageShape::new(4, 84, 84, ImageLayout::Chw).unwrap(),
            Conv2dSpec::new(32, 8, 4),
        ),
        (
            ImageShape::new(3, 96, 96, ImageLayout::Hwc).unwrap(),
            Conv2dSpec::new(16, 8, 4).padding(2),
        ),
        (
            ImageShape::new(32, 20, 20, ImageLayout::Hwc).unwrap(),
            Conv2dSpec::new(64, 4, 2),
        ),
        (
            ImageShape::new(5, 13, 9, ImageLayout::Chw).unwrap(),
            Conv2dSpec::new(7, 3, 2).padding(1),
        ),
    ];
    for (input, spec) in cases {
        let layer =
            Conv2d::new(&dev, input, spec, Init::default(), &mut nn::seeded_rng(3)).unwrap();
        for batch in [2, 8, 37] {
            let x = values(batch * input.len(), 8);
            let all = layer.forward_values(&x, batch, Activation::ReLU).unwrap();
            let one_by_one: Vec<f32> = x
                .chunks(input.len())
                .flat_map(|img| layer.forward_values(img, 1, Activation::ReLU).unwrap())
                .collect();
            assert_eq!(all, one_by_one, "{input:?} {spec:?} batch {batch}");
        }
    }
}

/// The exported CNN is PyTorch's: conv weights `[out, in, k, k]` holding
/// [`Conv2d::weight_torch_order`] (which the direct-loop tests above pin to
/// PyTorch's convolution), biases as they are; a file written from one
/// encoder loads into another of the same shape and gives its outputs.
#[test]
fn cnn_exports_in_pytorch_layout_and_round_trips() {
    let dev = Cpu::default();
    let input = ImageShape::new(3, 20, 20, ImageLayout::Hwc).unwrap();
    let spec = CnnSpec::new(&[8, 4], &[4, 3], &[2, 1], &[1, 0])
        .unwrap()
        .pool(1, 1)
        .input_scale(1.0 / 255.0);
    let a = Cnn::new(&dev, input, &spec, &mut nn::seeded_rng(1)).unwrap();
    let mut b = Cnn::new(&dev, input, &spec, &mut nn::seeded_rng(2)).unwrap();
    let tensors = nn::safetensors::export_tensors("enc", &a);
    let names: Vec<&str> = tensors.iter().map(|t| t.0.as_str()).collect();
    assert_eq!(
        names,
        ["enc.0.weight", "enc.0.bias", "enc.2.weight", "enc.2.bias"]
    );
    assert_eq!(tensors[0].1, vec![8, 3, 4, 4]);
    assert_eq!(tensors[2].1, vec![4, 8, 3, 3]);
    assert_eq!(tensors[0].2, a.convs[0].weight_torch_order());
    assert_eq!(tensors[2].2, a.convs[1].weight_torch_order());
    assert_eq!(tensors[1].2, a.convs[0].bias().as_vec());
    let stored = a.convs[1].weight().as_vec();
    assert_eq!(
        nn::conv_weight_from_torch(&tensors[2].2, 3, 8, 4),
        stored,
        "from_torch inverts to_torch"
    );

    let x: Vec<f32> = values(2 * input.len(), 3)
        .into_iter()
        .map(|v| ((v + 1.0) * 127.5).round())
        .collect();
    assert_ne!(
        a.forward_slice(&x, 2).unwrap(),
        b.forward_slice(&x, 2).unwrap()
    );
    let bytes = nn::safetensors::encode(&[("enc", &a)], &Default::default()).unwrap();
    nn::safetensors::decode_into(&mut [("enc", &mut b)], &bytes).unwrap();
    assert_eq!(
        b.forward_slice(&x, 2).unwrap(),
        a.forward_slice(&x, 2).unwrap()
    );
    assert_eq!(a.architecture()["filters"], serde_json::json!([8, 4]));
}

/// `input_scale` multiplies the input before the first layer, on the tape
/// path and the tape-free path alike; a zero or non-finite scale is refused.
#[test]
fn cnn_input_scale_is_a_factor_on_the_input() {
    let dev = Cpu::default();
    let input = ImageShape::new(2, 9, 9, ImageLayout::Chw).unwrap();
    let base = CnnSpec::new(&[3], &[3], &[2], &[1]).unwrap();
    let scaled = Cnn::new(
        &dev,
        input,
        &base.clone().input_scale(0.25),
        &mut nn::seeded_rng(5),
    )
    .unwrap();
    let plain = Cnn::new(&dev, input, &base.clone(), &mut nn::seeded_rng(5)).unwrap();
    let x = values(3 * input.len(), 6);
    let quarter: Vec<f32> = x.iter().map(|v| v * 0.25).collect();
    let want = plain.forward_slice(&quarter, 3).unwrap();
    assert_eq!(scaled.forward_slice(&x, 3).unwrap(), want);
    let taped = scaled
        .forward(
            dev.tensor_from_vec(x.clone(), (3, input.len()))
                .leaky_trace(),
        )
        .unwrap();
    assert_eq!(taped.as_vec(), want);
    for bad in [0.0, -1.0, f32::NAN] {
        let e = Cnn::new(
            &dev,
            input,
            &base.clone().input_scale(bad),
            &mut nn::seeded_rng(5),
        );
        assert!(e.is_err(), "scale {bad} accepted");
    }
}
