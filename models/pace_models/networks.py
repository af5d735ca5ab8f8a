"""The forecaster's networks: a map U-Net and a subgoal U-Net, both FiLM-conditioned on the instructions.

Paper (section IV): 4 encoder + 4 decoder stages, widths {32, 64, 128, 256}, 512-channel bottleneck, skip
connections at each scale, FiLM from the instruction embedding on the spatial features. The map network
takes Level-1 (one-hot, 3 channels) and outputs Level-2 logits; the subgoal network takes the predicted
Level-2 (class probabilities) and outputs a heatmap of G2. Both are trained jointly.

Two configurations share this code (see CONFIGS):
  paper   exactly the paper's widths at 240 x 240 (10.6 GMAC per network).
  compact half the widths, and a stride-2 stem after padding 240 -> 256, so the U-Net runs at 128 x 128
          (about 0.8 GMAC per network, 13x cheaper); an up-conv head returns to 256 and the output is
          cropped back to 240. Input and output stay 240 x 240 at 0.1 m.
  compact-skip  compact plus a full-resolution skip: the network's own input through one 3x3 convolution
          (8 channels, ReLU) at 256 x 256, concatenated with the up-sampled features before the head's
          3x3 convolution (FullResHead): the head sees the input cell by cell, where the decoder's
          features are shared by each 2 x 2 block. 0.09 GMAC more per network (2.61 against 2.43 GMAC
          for both). `widen_state_dict` turns compact weights into
          compact-skip weights with the same outputs, to train on from a compact model.

Class channels everywhere: 0 = unknown (-1), 1 = free (0), 2 = occupied (1), i.e. channel = cell value + 1.
"""
import copy
import dataclasses
import json

import torch
import torch.nn as nn
import torch.nn.functional as F

from . import encoding, subgoal

NUM_CLASSES = 3
GRID = 240


@dataclasses.dataclass
class NetConfig:
    name: str
    widths: tuple = (32, 64, 128, 256)
    bottleneck: int = 512
    stem_stride: int = 1      # 2: stride-2 stem, U-Net at half resolution
    pad_to: int = 240         # input padded (with "unknown") to this size before the stem
    embed_dim: int = 128      # instruction embedding width
    heatmap_sigma_cells: float = 5.0  # Gaussian target for G2, standard deviation in 0.1 m cells
    full_res_skip: int = 0    # stride-2 stem only: channels of a full-resolution branch of the input into the head

    def to_json(self):
        d = dataclasses.asdict(self)
        d["widths"] = list(self.widths)
        if not self.full_res_skip:
            del d["full_res_skip"]  # configs without the branch keep their recorded form
        return d

    @staticmethod
    def from_json(d):
        d = dict(d)
        d["widths"] = tuple(d["widths"])
        return NetConfig(**d)


CONFIGS = {
    "paper": NetConfig(name="paper"),
    "compact": NetConfig(name="compact", widths=(16, 32, 64, 128), bottleneck=256, stem_stride=2, pad_to=256),
    "compact-skip": NetConfig(name="compact-skip", widths=(16, 32, 64, 128), bottleneck=256, stem_stride=2,
                              pad_to=256, full_res_skip=8),
}


class InstructionEmbedding(nn.Module):
    """Maps the 36-float one-hot encoding to an embedding; the all-zero vector is the null instruction."""

    def __init__(self, dim):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(encoding.ENCODING_SIZE, dim), nn.SiLU(), nn.Linear(dim, dim), nn.SiLU())

    def forward(self, e):
        return self.net(e)


class FiLM(nn.Module):
    """Feature-wise linear modulation (Perez et al. 2018): x * (1 + gamma(e)) + beta(e), per channel.

    Initialised to the identity (gamma = beta = 0), so conditioning is learned from a working U-Net.
    With `serving` set (ServingForecaster), the same affine map is computed by film_channels_last.
    """

    def __init__(self, embed_dim, channels):
        super().__init__()
        self.proj = nn.Linear(embed_dim, 2 * channels)
        nn.init.zeros_(self.proj.weight)
        nn.init.zeros_(self.proj.bias)
        self.serving = False

    def forward(self, x, emb):
        if self.serving:
            gamma, beta = self.proj(emb).chunk(2, dim=1)
            return film_channels_last(x, gamma, beta)
        gamma, beta = self.proj(emb).unsqueeze(-1).unsqueeze(-1).chunk(2, dim=1)
        return x * (1.0 + gamma) + beta


def film_channels_last(x, gamma, beta, min_run=64):
    """x * (1 + gamma) + beta per (sample, channel), for a channels-last x (B, C, H, W); gamma, beta (B, C).

    The same values as FiLM's broadcast (one rounding instead of two, via addcmul), computed on a view whose
    innermost run is at least `min_run` elements: k adjacent pixels side by side, gamma and beta tiled k
    times. torch 1.13's CPU kernels fall off their vector path when a broadcast's innermost run is shorter
    than a vector register (16 channels of bf16), which made the 16-channel FiLMs 6.4x slower than this
    (models/README.md, "Serving graph").
    """
    _, c, h, w = x.shape
    k = 1
    while k * c < min_run and w % (2 * k) == 0:
        k *= 2
    if k == 1:
        return torch.addcmul(beta[:, :, None, None], x, 1.0 + gamma[:, :, None, None])
    xv = x.permute(0, 2, 3, 1).reshape(-1, h, w // k, k * c)
    scale = (1.0 + gamma).repeat(1, k).reshape(-1, 1, 1, k * c)
    shift = beta.repeat(1, k).reshape(-1, 1, 1, k * c)
    return torch.addcmul(shift, xv, scale).reshape(-1, h, w, c).permute(0, 3, 1, 2)


class ConvBlock(nn.Module):
    """Two 3x3 conv + BatchNorm + ReLU, then FiLM."""

    def __init__(self, cin, cout, embed_dim):
        super().__init__()
        self.conv = nn.Sequential(
            nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
            nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))
        self.film = FiLM(embed_dim, cout)

    def forward(self, x, emb):
        return self.film(self.conv(x), emb)


class UpConv(nn.Module):
    """2x nearest upsampling and a 3x3 convolution: the decoder's "up-conv".

    Used instead of ConvTranspose2d, whose bf16 path in libtorch 1.13's TorchScript runtime fails (it treats
    the transposed weight as a regular one), so that one architecture serves fp32 and bf16 alike.
    """

    def __init__(self, cin, cout):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, 3, padding=1)

    def forward(self, x):
        return self.conv(F.interpolate(x, scale_factor=2.0, mode="nearest"))


class FullResHead(nn.Module):
    """The compact-skip head: up-sample the decoder's output 2x, concatenate a full-resolution branch of the
    network's input, 3x3 conv + ReLU, 1x1 conv to the outputs.

    The head convolution's input channels are the decoder's w0 first, then the branch's; with the branch's
    slice of that weight at zero the head equals compact's UpConv head (widen_state_dict).
    """

    def __init__(self, w0, in_channels, skip_channels, out_channels):
        super().__init__()
        self.skip = nn.Sequential(nn.Conv2d(in_channels, skip_channels, 3, padding=1), nn.ReLU(inplace=True))
        self.conv = nn.Conv2d(w0 + skip_channels, w0, 3, padding=1)
        self.out = nn.Conv2d(w0, out_channels, 1)

    def forward(self, x, full_res_input):
        x = F.interpolate(x, scale_factor=2.0, mode="nearest")
        x = torch.cat([x, self.skip(full_res_input)], dim=1)
        return self.out(F.relu(self.conv(x)))


class FilmUNet(nn.Module):
    """U-Net with FiLM on every encoder and decoder block."""

    def __init__(self, cfg: NetConfig, in_channels, out_channels):
        super().__init__()
        self.cfg = cfg
        w = list(cfg.widths)
        e = cfg.embed_dim
        self.embed = InstructionEmbedding(e)
        if cfg.stem_stride == 2:
            self.stem = nn.Sequential(nn.Conv2d(in_channels, w[0], 3, stride=2, padding=1, bias=False),
                                      nn.BatchNorm2d(w[0]), nn.ReLU(inplace=True))
            first_in = w[0]
        else:
            self.stem = nn.Identity()
            first_in = in_channels
        self.enc = nn.ModuleList()
        cin = first_in
        for c in w:
            self.enc.append(ConvBlock(cin, c, e))
            cin = c
        self.bottleneck = ConvBlock(w[-1], cfg.bottleneck, e)
        self.up = nn.ModuleList()
        self.dec = nn.ModuleList()
        cin = cfg.bottleneck
        for c in reversed(w):
            self.up.append(UpConv(cin, c))
            self.dec.append(ConvBlock(2 * c, c, e))
            cin = c
        if cfg.full_res_skip and cfg.stem_stride != 2:
            raise ValueError(f"config {cfg.name}: full_res_skip needs the stride-2 stem")
        if cfg.full_res_skip:
            self.head = FullResHead(w[0], in_channels, cfg.full_res_skip, out_channels)
        elif cfg.stem_stride == 2:
            self.head = nn.Sequential(UpConv(w[0], w[0]), nn.ReLU(inplace=True), nn.Conv2d(w[0], out_channels, 1))
        else:
            self.head = nn.Conv2d(w[0], out_channels, 1)

    def output_conv(self):
        """The final 1x1 convolution (its bias sets the initial output level)."""
        if isinstance(self.head, FullResHead):
            return self.head.out
        return self.head[-1] if isinstance(self.head, nn.Sequential) else self.head

    def forward(self, x, enc):
        emb = self.embed(enc)
        full_res = x
        x = self.stem(x)
        skips = []
        for block in self.enc:
            x = block(x, emb)
            skips.append(x)
            x = F.max_pool2d(x, 2)
        x = self.bottleneck(x, emb)
        for up, block, skip in zip(self.up, self.dec, reversed(skips)):
            x = block(torch.cat([up(x), skip], dim=1), emb)
        if isinstance(self.head, FullResHead):
            return self.head(x, full_res)
        return self.head(x)


def widens_to(source_config, cfg: NetConfig):
    """Whether weights recorded with `source_config` (a to_json dict) widen into `cfg` (widen_state_dict):
    cfg has the full-resolution branch and is otherwise the source's compact config."""
    return bool(cfg.full_res_skip) and source_config == dataclasses.replace(
        cfg, name="compact", full_res_skip=0).to_json()


def widen_state_dict(state, target):
    """A Forecaster state dict of compact (the UpConv head) -> `target`'s shape (compact-skip) with equal
    outputs. `target` is the compact-skip model's own state dict; it supplies the branch's initial weights.

    Everything but the heads is copied. Each head's 3x3 convolution keeps its weights on the decoder's
    channels and gets zeros on the branch's; its bias and the 1x1 convolution are copied; the branch's own
    convolution keeps target's initialisation, so it learns as soon as the zeros move.
    """
    out = {k: v.clone() for k, v in target.items()}
    for k, v in state.items():
        net, _, rest = k.partition(".head.")
        if not rest:
            if k not in out or out[k].shape != v.shape:
                raise ValueError(f"widen_state_dict: {k} {tuple(v.shape)} has no counterpart in the target")
            out[k] = v.clone()
            continue
        # compact's head: 0 = UpConv (its .conv), 2 = the 1x1 convolution
        target_key = {"0.conv.weight": "conv.weight", "0.conv.bias": "conv.bias",
                      "2.weight": "out.weight", "2.bias": "out.bias"}.get(rest)
        if target_key is None:
            raise ValueError(f"widen_state_dict: {k} is not a compact head parameter")
        tk = f"{net}.head.{target_key}"
        if target_key == "conv.weight":
            widened = torch.zeros_like(out[tk])
            widened[:, :v.shape[1]] = v
            out[tk] = widened
        else:
            out[tk] = v.clone()
    return out


def one_hot_grid(cells):
    """int8/int64 grid (B, H, W) with values -1/0/1 -> float one-hot (B, 3, H, W)."""
    idx = (cells.long() + 1).clamp(0, NUM_CLASSES - 1)
    return F.one_hot(idx, NUM_CLASSES).permute(0, 3, 1, 2).float()


class Forecaster(nn.Module):
    """Level-1 + instruction encoding -> Level-2 logits and the G2 heatmap logits, both (B, ., 240, 240)."""

    def __init__(self, cfg: NetConfig):
        super().__init__()
        self.cfg = cfg
        self.map_net = FilmUNet(cfg, NUM_CLASSES, NUM_CLASSES)
        self.subgoal_net = FilmUNet(cfg, NUM_CLASSES, 1)
        self.pad = (cfg.pad_to - GRID) // 2

    def _pad(self, x, unknown_fill):
        if self.pad == 0:
            return x
        p = self.pad
        x = F.pad(x, (p, p, p, p))
        if unknown_fill:
            # Padding is unknown space: set the unknown channel of the border to 1.
            mask = torch.ones_like(x[:, :1])
            mask[:, :, p:-p, p:-p] = 0
            x = torch.cat([x[:, :1] + mask, x[:, 1:]], dim=1)
        return x

    def _crop(self, x):
        if self.pad == 0:
            return x
        p = self.pad
        return x[:, :, p:-p, p:-p]

    def forward(self, level1_onehot, enc):
        map_logits = self._crop(self.map_net(self._pad(level1_onehot, True), enc))
        probs = torch.softmax(map_logits.float(), dim=1)
        heat_logits = self._crop(self.subgoal_net(self._pad(probs, True), enc))
        return map_logits, heat_logits[:, 0]


class ExportedForecaster(nn.Module):
    """The serving graph: raw int8 Level-1 and the encoding in; classes, confidence and heatmap out.

    forward(level1: int8 (B, 240, 240), enc: float (B, 36)) ->
        level2: int8 (B, 240, 240) values -1/0/1, confidence: float (B, 240, 240) probability of that class,
        heatmap: float (B, 240, 240) in 0..1: the subgoal logits through `heatmap` (subgoal.HEATMAP_ACTIVATION
        of the training loss): "sigmoid" (mse, focal; the default) or "spatial-softmax" (spatial-ce).
    """

    def __init__(self, model: Forecaster, heatmap="sigmoid"):
        super().__init__()
        self.model = model
        self.heatmap = heatmap

    def forward(self, level1, enc):
        map_logits, heat_logits = self.model(one_hot_grid(level1), enc)
        probs = torch.softmax(map_logits.float(), dim=1)
        conf, cls = probs.max(dim=1)
        return (cls - 1).to(torch.int8), conf, subgoal.heatmap_from_logits(heat_logits, self.heatmap)


class ServingForecaster(nn.Module):
    """The graph export traces: ExportedForecaster's contract and math, arranged for CPU inference.

    - Weights and activations in `dtype` (float32 or bfloat16; softmax, confidence and heatmap in float32),
      channels-last, with no autocast casts in the graph.
    - The padded one-hot input is built from the int8 grid padded with -1 (unknown), which equals
      Forecaster._pad of one_hot_grid for cells in {-1, 0, 1} (the runtime admits no others).
    - FiLM through film_channels_last.
    - The heatmap through `heatmap`, as ExportedForecaster (in float32).
    tests/models compare it with ExportedForecaster; models/README.md, "Serving graph", has the timings.
    """

    def __init__(self, model: Forecaster, dtype=torch.float32, heatmap="sigmoid"):
        super().__init__()
        self.model = copy.deepcopy(model).to(dtype).to(memory_format=torch.channels_last).eval()
        for m in self.model.modules():
            if isinstance(m, FiLM):
                m.serving = True
        self.dtype = dtype
        self.heatmap = heatmap

    def forward(self, level1, enc):
        f = self.model
        p = f.pad
        e = enc.to(self.dtype)
        cells = F.pad(level1, (p, p, p, p), value=-1) if p else level1
        x = torch.stack([cells == -1, cells == 0, cells == 1], dim=1).to(self.dtype)
        map_logits = f._crop(f.map_net(x, e))
        probs = torch.softmax(map_logits.float(), dim=1)
        if p:
            # Forecaster._pad(probs, unknown_fill=True): the border is unknown with probability 1.
            q = torch.cat([F.pad(probs[:, :1], (p, p, p, p), value=1.0), F.pad(probs[:, 1:], (p, p, p, p))], dim=1)
        else:
            q = probs
        heat_logits = f._crop(f.subgoal_net(q.to(self.dtype), e))[:, 0]
        conf, cls = probs.max(dim=1)
        return (cls - 1).to(torch.int8), conf, subgoal.heatmap_from_logits(heat_logits, self.heatmap)


def count_macs(model, grid=GRID):
    """Multiply-accumulates of one forward pass of a Forecaster at batch 1 (convolutions and linears)."""
    macs = []

    def conv_hook(mod, inp, out):
        k = mod.kernel_size[0] * mod.kernel_size[1]
        macs.append(out.numel() * (mod.in_channels // mod.groups) * k)

    def linear_hook(mod, inp, out):
        macs.append(out.numel() * mod.in_features)

    hooks = [m.register_forward_hook(conv_hook) for m in model.modules() if isinstance(m, nn.Conv2d)]
    hooks += [m.register_forward_hook(linear_hook) for m in model.modules() if isinstance(m, nn.Linear)]
    with torch.no_grad():
        model(one_hot_grid(torch.zeros(1, grid, grid, dtype=torch.int8)), torch.zeros(1, encoding.ENCODING_SIZE))
    for h in hooks:
        h.remove()
    return int(sum(macs))


def count_parameters(m):
    return sum(p.numel() for p in m.parameters())


def config_json(cfg):
    return json.dumps(cfg.to_json(), sort_keys=True)
