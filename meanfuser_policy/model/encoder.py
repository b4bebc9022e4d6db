"""Scene encoder: BEV image -> BEV tokens, ego status -> a status token, learned queries -> context tokens.

A TransFuser-style perception stem, cut to what a 128 x 64 BEV image on 2 CPU cores can train
(MeanFuser uses TransFuser's ResNet-34 camera + LiDAR branch; DESIGN.md section 5):

1. an image backbone over the normalised BEV image: ``"small_cnn"`` (default, four conv blocks, stride 8)
   or torchvision ``"resnet18"`` / ``"resnet34"`` (randomly initialised: no weights can be downloaded),
   followed by a 1x1 projection to ``d_model``; every feature-map cell is a BEV token, plus a learned
   position. With BEV history the frames arrive stacked as channels (``3 x frames``): the first
   convolution sees where every car was and is, i.e. its speed relative to the ego;
2. the ego status (speed, acceleration, yaw rate, command one-hot; normalised by the LeRobot
   preprocessor) through a linear layer: one status token;
3. ``1 + num_context_tokens`` learned queries through a small decoder over ``[BEV tokens; status token]``:
   the first output is the ego/trajectory query (the TransFuser-style regression baseline reads it),
   the others are the context tokens the head and the ARM attend to.

The map auxiliary head (conv3x3 -> ReLU -> conv1x1 to the semantic classes) reads the backbone's feature
map and is upsampled to the label's resolution for the cross-entropy.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
import torchvision
from einops import rearrange
from torch import Tensor, nn

from meanfuser_policy.model.attention import DecoderLayer, init_weights

BACKBONES = ("small_cnn", "resnet18", "resnet34")


def _conv_block(c_in: int, c_out: int, stride: int) -> nn.Module:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, stride, 1), nn.GroupNorm(8, c_out), nn.ReLU())


def make_backbone(name: str, channels: int, in_channels: int = 3) -> tuple[nn.Module, int]:
    """The backbone over ``in_channels`` input channels and its output channels; see the module docstring."""
    if name == "small_cnn":
        net = nn.Sequential(
            _conv_block(in_channels, 32, 2), _conv_block(32, 64, 2), _conv_block(64, channels, 2), _conv_block(channels, channels, 1)
        )
        return net, channels
    if name in ("resnet18", "resnet34"):
        resnet = getattr(torchvision.models, name)(weights=None)
        if in_channels != 3:
            resnet.conv1 = nn.Conv2d(in_channels, 64, kernel_size=7, stride=2, padding=3, bias=False)
        # Up to layer3 (stride 16): a 128 x 64 image keeps an 8 x 4 grid of tokens.
        return nn.Sequential(resnet.conv1, resnet.bn1, resnet.relu, resnet.maxpool, resnet.layer1, resnet.layer2, resnet.layer3), 256
    raise ValueError(f"backbone: expected one of {BACKBONES}, got {name!r}")


class SceneEncoder(nn.Module):
    """``forward(image (B, C, H, W), state (B, S)) -> dict`` (``C`` = 3 x BEV frames) with ``bev_tokens (B, N, D)``,
    ``ego_token (B, D)``, ``context (B, C, D)`` and ``feature_map (B, D, h, w)``."""

    def __init__(
        self, image_shape: tuple[int, int, int], state_dim: int, backbone: str = "small_cnn", d_model: int = 128,
        num_heads: int = 8, ffn_dim: int = 512, num_context_tokens: int = 30, num_layers: int = 3,
    ) -> None:
        super().__init__()
        self.backbone, channels = make_backbone(backbone, d_model, in_channels=image_shape[0])
        self.project = nn.Conv2d(channels, d_model, 1)
        with torch.no_grad():
            h, w = self.backbone(torch.zeros(1, *image_shape)).shape[-2:]
        self.grid = (int(h), int(w))
        self.num_bev_tokens = self.grid[0] * self.grid[1]
        self.bev_pos = nn.Parameter(torch.zeros(1, self.num_bev_tokens, d_model))
        self.status = nn.Linear(state_dim, d_model)
        self.queries = nn.Parameter(torch.zeros(1, 1 + num_context_tokens, d_model))
        self.layers = nn.ModuleList(DecoderLayer(d_model, num_heads, ffn_dim) for _ in range(num_layers))
        init_weights(self.layers)
        nn.init.normal_(self.bev_pos, std=0.02)
        nn.init.normal_(self.queries, std=0.02)

    def forward(self, image: Tensor, state: Tensor) -> dict[str, Tensor]:
        feature_map = self.project(self.backbone(image))
        bev_tokens = rearrange(feature_map, "b d h w -> b (h w) d") + self.bev_pos
        status = self.status(state)[:, None]
        memory = torch.cat([bev_tokens, status], dim=1)
        x = self.queries.expand(image.shape[0], -1, -1)
        for layer in self.layers:
            x, _ = layer(x, memory)
        return {"bev_tokens": bev_tokens, "ego_token": x[:, 0], "context": x[:, 1:], "feature_map": feature_map}


class MapHead(nn.Module):
    """BEV semantic segmentation from the feature map: logits ``(B, classes, H, W)`` at the label's size."""

    def __init__(self, d_model: int, num_classes: int, hidden: int = 64) -> None:
        super().__init__()
        self.net = nn.Sequential(nn.Conv2d(d_model, hidden, 3, padding=1), nn.ReLU(), nn.Conv2d(hidden, num_classes, 1))

    def forward(self, feature_map: Tensor, size: tuple[int, int]) -> Tensor:
        return F.interpolate(self.net(feature_map), size=size, mode="bilinear", align_corners=False)

    def loss(self, feature_map: Tensor, semantic: Tensor) -> Tensor:
        """Cross-entropy against the class indices ``semantic (B, H, W)``."""
        return F.cross_entropy(self(feature_map, tuple(semantic.shape[-2:])), semantic.long())

    def add_loss(self, total: Tensor, parts: dict[str, float], feature_map: Tensor, semantic: Tensor | None, weight: float) -> Tensor:
        """``total + weight * loss`` (and ``parts["loss_map"]``) when a label is given and the weight is
        positive; ``total`` unchanged otherwise. Every planner's auxiliary map loss goes through here."""
        if semantic is None or weight <= 0:
            return total
        loss_map = self.loss(feature_map, semantic)
        parts["loss_map"] = loss_map.item()
        return total + weight * loss_map
