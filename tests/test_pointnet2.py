"""PointNet++ ops against brute-force references."""

from __future__ import annotations

import numpy as np
import torch

from houseditto.models.pointnet2 import (
    PointNet2Seg,
    ball_query,
    farthest_point_sample,
    gather,
    three_nn_interpolate,
)


def _cloud(b=2, n=300, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.rand(b, n, 3, generator=g)


def test_fps_matches_a_naive_loop():
    xyz = _cloud()
    idx = farthest_point_sample(xyz, 20)
    for b in range(xyz.shape[0]):
        pts = xyz[b].numpy()
        chosen = [0]
        dist = np.full(len(pts), np.inf)
        for _ in range(19):
            dist = np.minimum(dist, ((pts - pts[chosen[-1]]) ** 2).sum(1))
            chosen.append(int(dist.argmax()))
        assert idx[b].tolist() == chosen


def test_ball_query_returns_the_nearest_inside_the_radius():
    xyz = _cloud(n=400)
    centres = gather(xyz, farthest_point_sample(xyz, 10))
    idx = ball_query(0.2, 8, xyz, centres)
    for b in range(2):
        for m in range(10):
            d = ((xyz[b] - centres[b, m]) ** 2).sum(-1).sqrt().numpy()
            inside = np.flatnonzero(d <= 0.2)
            want = inside[np.argsort(d[inside])][:8]
            got = idx[b, m].numpy()
            assert set(got.tolist()) == set(want.tolist())  # padded slots repeat the nearest
            assert np.all(d[got] <= 0.2 + 1e-6)


def test_three_nn_interpolation_matches_brute_force():
    src, dst = _cloud(n=50, seed=1), _cloud(n=30, seed=2)
    feats = torch.randn(2, 50, 4, generator=torch.Generator().manual_seed(3))
    out = three_nn_interpolate(dst, src, feats)
    for b in range(2):
        for i in range(30):
            d2 = ((src[b] - dst[b, i]) ** 2).sum(-1)
            nn_idx = torch.argsort(d2)[:3]
            w = 1.0 / (d2[nn_idx] + 1e-8)
            ref = (feats[b, nn_idx] * (w / w.sum())[:, None]).sum(0)
            torch.testing.assert_close(out[b, i], ref, rtol=1e-4, atol=1e-5)


def test_segmentation_net_shapes_and_gradients():
    net = PointNet2Seg(3, [(64, [0.1, 0.2], [8, 16], [[16, 16], [16, 32]]),
                           (16, [0.3], [16], [[32, 64]])], [[64], [32]])
    xyz = _cloud(n=256)
    out = net(xyz, torch.rand(2, 256, 3))
    assert out.shape == (2, 256, 32)
    out.sum().backward()
    assert all(p.grad is not None for p in net.parameters())


def test_shared_mlp_in_eval_mode_folds_batch_norm_into_the_same_map():
    from houseditto.models.pointnet2 import SharedMLP

    torch.manual_seed(0)
    mlp = SharedMLP([5, 16, 8])
    for bn in mlp.norms:  # statistics and affine terms that are not the identity
        bn.running_mean.uniform_(-1, 1)
        bn.running_var.uniform_(0.2, 3)
        bn.weight.data.uniform_(0.5, 2)
        bn.bias.data.uniform_(-1, 1)
    x = torch.randn(3, 40, 5)
    mlp.eval()
    ref = x
    for lin, bn in zip(mlp.linears, mlp.norms):  # the unfolded eval-mode layers
        ref = torch.relu(bn(lin(ref).reshape(-1, lin.out_features))).reshape(3, 40, -1)
    with torch.inference_mode():
        torch.testing.assert_close(mlp(x), ref, rtol=1e-5, atol=1e-5)
    mlp.train()
    assert not torch.equal(mlp(x), ref)  # training mode normalises by the batch, as before
