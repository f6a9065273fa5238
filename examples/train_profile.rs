//! Where a training step's time goes at HalfCheetah sizes (E=15, B=50, H=400): a profiling aid
//! for the speed issue, not a benchmark (`make bench` has those).
use candle_core::{Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use mcts_cem::model::{Ensemble, EnsembleShape, RewardModel};
use mcts_cem::rng::stream;
use std::time::Instant;

fn ms(t: Instant, n: usize) -> f64 {
    t.elapsed().as_secs_f64() * 1e3 / n as f64
}

fn main() {
    let shape = EnsembleShape { members: 15, input: 25, output: 19, hidden: 400, min_logvar: -5.0, max_logvar: -1.0 };
    let ens = Ensemble::new(shape, &mut stream(&["p"])).unwrap();
    let reward = RewardModel::new(25, 400, &mut stream(&["r"])).unwrap();
    let x = Tensor::zeros((15, 50, 25), candle_core::DType::F32, &Device::Cpu).unwrap();
    let y = Tensor::zeros((15, 50, 19), candle_core::DType::F32, &Device::Cpu).unwrap();
    let rx = Tensor::zeros((750, 25), candle_core::DType::F32, &Device::Cpu).unwrap();
    let ry = Tensor::zeros((750, 1), candle_core::DType::F32, &Device::Cpu).unwrap();
    let mut vars = ens.vars();
    vars.extend(reward.vars());
    let mut adam = AdamW::new(vars.clone(), ParamsAdamW { weight_decay: 0.0, ..Default::default() }).unwrap();
    let n = 10;
    let t = Instant::now();
    for _ in 0..n {
        ens.nll_per_member(&x, &y).unwrap().sum_all().unwrap().backward().unwrap();
    }
    println!("ensemble forward+backward: {:.1} ms", ms(t, n));
    let t = Instant::now();
    for _ in 0..n {
        reward.mse(&rx, &ry).unwrap().backward().unwrap();
    }
    println!("reward forward+backward:   {:.1} ms", ms(t, n));
    let loss = (ens.nll_per_member(&x, &y).unwrap().sum_all().unwrap() + reward.mse(&rx, &ry).unwrap()).unwrap();
    let grads = loss.backward().unwrap();
    let t = Instant::now();
    for _ in 0..n {
        adam.step(&grads).unwrap();
    }
    println!("candle AdamW step:         {:.1} ms", ms(t, n));
}
