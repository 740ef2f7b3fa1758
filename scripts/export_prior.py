#!/usr/bin/env python3
"""Export a diffusion UNet as a Telligram TorchScript prior (`--prior torchscript:DIR`).

A prior folder holds
  manifest.json            what the Rust side needs to drive the module (see `manifest()` below)
  unet.pt                  the TorchScript denoiser: forward(sample [B,C,R,R] float32,
                           timestep [B] float32, text [B,L,D] float32) -> [B,C_out,R,R]
  embeddings.safetensors   one text embedding [L,D] per prompt, the empty prompt included
                           (classifier-free guidance)

Commands
  tiny OUT [--prompt P ...]      a tiny randomly initialised UNet with DeepFloyd IF stage I's
                                 interface, built from a config alone (no download); also writes
                                 parity.safetensors (inputs and Python outputs) for the tests
  diffusers MODEL OUT --prompt P ...
                                 a diffusers pipeline folder or hub id with `unet/` and
                                 `scheduler/` (default: DeepFloyd/IF-I-M-v1.0, the paper's prior;
                                 it needs the weights, e.g. after `huggingface-cli login` and
                                 accepting DeepFloyd's licence) and its T5 text encoder
  embed DIR --prompt P ...       add prompts' text embeddings to an exported prior
  tiny-pipeline OUT              a tiny random diffusers pipeline folder in IF's layout (unet/,
                                 scheduler/, tokenizer/, text_encoder/) for testing `diffusers`
  setup                          only create the virtual environment

The script runs itself inside its own virtual environment (created on first use under
$XDG_CACHE_HOME/telligram): torch pinned to the version the project links (2.13.0, shared with
the libtorch environment scripts/setup.sh makes when it exists), diffusers from PyPI.
"""

import argparse
import hashlib
import json
import os
import subprocess
import sys
import venv
from pathlib import Path

TORCH_VERSION = "2.13.0"
DIFFUSERS_VERSION = "0.42.0"
FORMAT = "telligram-torchscript-prior"
EMPTY_KEY = "<empty>"
CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "telligram"
VENV = CACHE / f"export-prior-torch-{TORCH_VERSION}"
TORCH_VENV = CACHE / f"torch-{TORCH_VERSION}"


def say(msg):
    print(f"[export_prior] {msg}", file=sys.stderr, flush=True)


def fail(msg):
    say(f"error: {msg}")
    sys.exit(1)


# --- the virtual environment ------------------------------------------------------------

def in_venv():
    return Path(sys.prefix).resolve() == VENV.resolve()


def ensure_venv(extra=()):
    """Creates (idempotently) the venv and installs what the command needs."""
    py = VENV / "bin" / "python"
    marker = VENV / ".complete"
    if not marker.exists():
        say(f"creating the export environment in {VENV} (once per machine)")
        venv.EnvBuilder(with_pip=True, clear=True).create(VENV)
        site = subprocess.check_output(
            [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], text=True
        ).strip()
        shared = sorted(TORCH_VENV.glob("lib/python*/site-packages"))
        if shared and (TORCH_VENV / ".complete").exists():
            # Share the multi-GB torch install of scripts/setup.sh instead of a second copy.
            Path(site, "telligram-torch.pth").write_text(f"{shared[0]}\n")
        else:
            pip(py, [f"torch=={TORCH_VERSION}"])
        pip(py, [f"diffusers=={DIFFUSERS_VERSION}", "safetensors", "numpy"])
        check = subprocess.run(
            [str(py), "-c", f"import torch, diffusers; assert torch.__version__.startswith('{TORCH_VERSION}')"],
            capture_output=True, text=True)
        if check.returncode != 0:
            fail(f"the export environment does not import torch {TORCH_VERSION} and diffusers:\n{check.stderr}")
        marker.write_text("ok\n")
    missing = [p for p in extra if subprocess.run(
        [str(py), "-c", f"import {p[1]}"], capture_output=True).returncode != 0]
    if missing:
        pip(py, [p[0] for p in missing])
    return py


def pip(py, packages):
    say(f"pip install {' '.join(packages)}")
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", *packages])
    if r.returncode != 0:
        fail(f"pip could not install {' '.join(packages)}")


# --- the module ---------------------------------------------------------------------------

def make_wrapper(unet, resolution, channels, out_channels, tokens, dim):
    """A scripted wrapper around the traced UNet that refuses inputs it was not exported for,
    and carries its interface (`telligram_interface()`) so a manifest that lies is caught."""
    import torch

    class Interface(torch.nn.Module):
        def __init__(self, inner):
            super().__init__()
            self.inner = inner
            self.resolution = resolution
            self.channels = channels
            self.out_channels = out_channels
            self.tokens = tokens
            self.dim = dim

        def forward(self, sample: torch.Tensor, timestep: torch.Tensor, text: torch.Tensor) -> torch.Tensor:
            if sample.dim() != 4 or sample.size(1) != self.channels or sample.size(2) != self.resolution \
                    or sample.size(3) != self.resolution:
                raise RuntimeError(
                    f"this prior takes [B, {self.channels}, {self.resolution}, {self.resolution}] samples")
            if text.dim() != 3 or text.size(1) != self.tokens or text.size(2) != self.dim:
                raise RuntimeError(f"this prior takes [B, {self.tokens}, {self.dim}] text embeddings")
            return self.inner(sample, timestep, text)

        @torch.jit.export
        def telligram_interface(self) -> list[int]:
            return [self.resolution, self.channels, self.out_channels, self.tokens, self.dim]

    class Call(torch.nn.Module):
        def __init__(self, u):
            super().__init__()
            self.u = u

        def forward(self, sample, timestep, text):
            return self.u(sample, timestep, encoder_hidden_states=text, return_dict=False)[0]

    call = Call(unet).eval()
    ex = (torch.zeros(2, channels, resolution, resolution), torch.tensor([10.0, 500.0]),
          torch.zeros(2, tokens, dim))
    with torch.no_grad():
        traced = torch.jit.trace(call, ex, check_trace=False)
    return torch.jit.script(Interface(traced))


def manifest(name, source, resolution, channels, out_channels, prediction, alphas, tokens, dim,
             template, ink="dark", clip_sample=True, dtype="float32"):
    """The manifest the Rust side reads (src/prior/torchscript.rs)."""
    return {
        "format": FORMAT,
        "version": 1,
        "name": name,
        "source": source,
        "module": "unet.pt",
        # The model's image side and channels; Stage 1's grey occupancy is mapped to these.
        "resolution": resolution,
        "channels": channels,
        # Output channels: the first `channels` are the prediction (IF adds learned variance).
        "out_channels": out_channels,
        # "epsilon", "sample" (x0) or "v_prediction".
        "prediction": prediction,
        # Whether the figure is dark ink on a light ground ("dark", as in photographs and icons)
        # or light on dark.
        "ink": ink,
        # Whether the x0 estimate is clipped to [-1, 1] (as diffusers' schedulers do).
        "clip_sample": clip_sample,
        "dtype": dtype,
        # ᾱ_t for t = 0 .. T-1 (decreasing); the prior finds the (fractional) timestep of a
        # Stage 1 noise level in this table.
        "alphas_cumprod": [float(a) for a in alphas],
        "condition": {
            "kind": "text-embeddings",
            "file": "embeddings.safetensors",
            "tokens": tokens,
            "dim": dim,
            "template": template,
            # prompt -> tensor name in the embeddings file ("" is the unconditional prompt),
            # filled in by write_prior
            "prompts": {},
        },
    }


def key_for(prompt):
    return EMPTY_KEY if prompt == "" else "prompt:" + prompt


def write_prior(out, module, man, embeddings):
    from safetensors.torch import save_file

    out.mkdir(parents=True, exist_ok=True)
    module.save(str(out / "unet.pt"))
    save_file({key_for(p): e.contiguous().float() for p, e in embeddings.items()},
              str(out / "embeddings.safetensors"))
    man["condition"]["prompts"] = {p: key_for(p) for p in sorted(embeddings)}
    (out / "manifest.json").write_text(json.dumps(man, indent=1) + "\n")
    say(f"wrote {out} ({len(embeddings)} prompts: {', '.join(repr(p) for p in sorted(embeddings))})")


# --- the tiny model (tests) ---------------------------------------------------------------

TINY = dict(
    # DeepFloyd IF stage I's UNet layout, scaled down: pixel space, 3 channels in, 6 out
    # (ε and a learned variance), T5-like text embeddings projected into the attention.
    sample_size=32, in_channels=3, out_channels=6, layers_per_block=1,
    block_out_channels=(16, 32),
    down_block_types=("ResnetDownsampleBlock2D", "SimpleCrossAttnDownBlock2D"),
    up_block_types=("SimpleCrossAttnUpBlock2D", "ResnetUpsampleBlock2D"),
    mid_block_type="UNetMidBlock2DSimpleCrossAttn",
    cross_attention_dim=32, attention_head_dim=8, norm_num_groups=8,
    encoder_hid_dim=24, encoder_hid_dim_type="text_proj",
    addition_embed_type="text", addition_embed_type_num_heads=2,
    resnet_time_scale_shift="scale_shift", act_fn="gelu",
)
TINY_TOKENS = 8


def tiny_embedding(prompt, tokens, dim):
    """A fixed pseudo-random embedding per prompt (there is no text encoder for a random model)."""
    import torch

    seed = int.from_bytes(hashlib.sha256(prompt.encode()).digest()[:8], "little")
    g = torch.Generator().manual_seed(seed)
    return torch.randn(tokens, dim, generator=g)


def tiny_stamp(args):
    """What a tiny export depends on: this script and the arguments."""
    h = hashlib.sha256(Path(__file__).read_bytes())
    h.update(json.dumps([sorted(set(args.prompt)), args.seed]).encode())
    return h.hexdigest()


def tiny_is_current(args):
    try:
        return Path(args.out, "stamp").read_text().strip() == tiny_stamp(args)
    except OSError:
        return False


def cmd_tiny(args):
    import shutil
    import torch
    from diffusers import DDPMScheduler, UNet2DConditionModel

    torch.manual_seed(args.seed)
    unet = UNet2DConditionModel(**TINY).eval()
    # A random UNet's outputs are tiny; scale the last layer so ε has a useful size.
    with torch.no_grad():
        unet.conv_out.weight.mul_(3.0)
    sched = DDPMScheduler(num_train_timesteps=1000, beta_schedule="squaredcos_cap_v2",
                          variance_type="learned_range", prediction_type="epsilon")
    r, c, co, dim = TINY["sample_size"], TINY["in_channels"], TINY["out_channels"], TINY["encoder_hid_dim"]
    module = make_wrapper(unet, r, c, co, TINY_TOKENS, dim)
    prompts = sorted(set(args.prompt) | {""})
    emb = {p: tiny_embedding(p, TINY_TOKENS, dim) for p in prompts}
    man = manifest("tiny random UNet (IF stage I interface)", f"tiny:seed={args.seed}", r, c, co, "epsilon",
                   sched.alphas_cumprod.tolist(), TINY_TOKENS, dim, "{}")
    # Built beside OUT and moved into place, so a reader never sees half a prior.
    final = Path(args.out)
    out = final.with_name(f"{final.name}.tmp{os.getpid()}")
    shutil.rmtree(out, ignore_errors=True)
    write_prior(out, module, man, emb)
    write_parity(out, module, man, emb, prompts)
    (out / "stamp").write_text(tiny_stamp(args) + "\n")
    shutil.rmtree(final, ignore_errors=True)
    try:
        out.rename(final)
    except OSError:
        # Another export of the same stamp got there first.
        shutil.rmtree(out, ignore_errors=True)
    say(f"ready: {final}")


def cmd_tiny_pipeline(args):
    """A tiny diffusers pipeline folder laid out as DeepFloyd IF's (unet/, scheduler/, tokenizer/,
    text_encoder/) with random weights and a small trained SentencePiece vocabulary: what the
    `diffusers` command reads, so its whole path (loading, T5 embeddings, tracing) runs offline."""
    import sentencepiece as spm
    import torch
    from diffusers import DDPMScheduler, UNet2DConditionModel
    from transformers import T5Config, T5EncoderModel, T5Tokenizer

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(args.seed)
    unet = UNet2DConditionModel(**TINY)
    with torch.no_grad():
        unet.conv_out.weight.mul_(3.0)
    unet.save_pretrained(str(out / "unet"))
    DDPMScheduler(num_train_timesteps=1000, beta_schedule="squaredcos_cap_v2", variance_type="learned_range",
                  prediction_type="epsilon").save_pretrained(str(out / "scheduler"))
    words = ("a black silhouette of on white background camel cat dog horse bird fish tree house "
             "violin cello merlion lion elephant owl boat car star heart moon sun").split()
    corpus = out / "spm-corpus.txt"
    corpus.write_text("\n".join(" ".join(words[i:] + words[:i]) for i in range(len(words))) + "\n")
    spm.SentencePieceTrainer.train(input=str(corpus), model_prefix=str(out / "spm"), vocab_size=120,
                                   model_type="unigram", character_coverage=1.0, pad_id=0, eos_id=1,
                                   unk_id=2, bos_id=-1, hard_vocab_limit=False, minloglevel=2)
    sp = spm.SentencePieceProcessor(model_file=str(out / "spm.model"))
    tok = T5Tokenizer(vocab=[(sp.id_to_piece(i), sp.get_score(i)) for i in range(sp.get_piece_size())],
                      extra_ids=0)
    tok.save_pretrained(str(out / "tokenizer"))
    cfg = T5Config(vocab_size=len(tok), d_model=TINY["encoder_hid_dim"], d_kv=8, d_ff=32, num_layers=1,
                   num_heads=2)
    T5EncoderModel(cfg).eval().save_pretrained(str(out / "text_encoder"))
    for f in ("spm.model", "spm.vocab", "spm-corpus.txt"):
        (out / f).unlink()
    say(f"wrote the tiny pipeline folder {out}")


# --- parity: the prior's mapping, in Python (the Rust side must give the same) ------------

def fractional_timestep(alphas, ab):
    """The fractional t with ᾱ(t) = ab on the (decreasing) table, clamped to its ends."""
    a = alphas
    if ab >= a[0]:
        return 0.0
    if ab <= a[-1]:
        return float(len(a) - 1)
    lo, hi = 0, len(a) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if a[mid] >= ab:
            lo = mid
        else:
            hi = mid
    return lo + (a[lo] - ab) / (a[lo] - a[hi])


def reference_prediction(module, man, emb, x_t, ab, prompt, guidance):
    """What the Rust prior computes (src/prior/torchscript.rs), written out again in Python:
    grey x_t [N,1,H,W] (ink = +1) -> the model's space -> ε -> x0 -> back to grey x0."""
    import torch
    import torch.nn.functional as F

    n, _, h, w = x_t.shape
    r, c = man["resolution"], man["channels"]
    s = -1.0 if man["ink"] == "dark" else 1.0
    x = x_t * s
    if (h, w) != (r, r):
        x = F.interpolate(x, size=(r, r), mode="bilinear", align_corners=False, antialias=(h > r))
    x = x.expand(n, c, r, r).contiguous()
    t = torch.full((n,), fractional_timestep(man["alphas_cumprod"], ab))
    cond = emb[prompt].unsqueeze(0).expand(n, -1, -1)
    with torch.no_grad():
        if guidance == 1.0:
            out = module(x, t, cond)[:, :c]
        else:
            unc = emb[""].unsqueeze(0).expand(n, -1, -1)
            both = module(torch.cat([x, x]), torch.cat([t, t]), torch.cat([cond, unc]))[:, :c]
            oc, ou = both[:n], both[n:]
            out = ou + guidance * (oc - ou)
    sa, sb = ab ** 0.5, (1.0 - ab) ** 0.5
    if man["prediction"] == "epsilon":
        x0 = (x - sb * out) / sa
    elif man["prediction"] == "sample":
        x0 = out
    else:
        x0 = sa * x - sb * out
    if man["clip_sample"]:
        x0 = x0.clamp(-1.0, 1.0)
    x0 = x0.mean(dim=1, keepdim=True) * s
    if (h, w) != (r, r):
        x0 = F.interpolate(x0, size=(h, w), mode="bilinear", align_corners=False)
    return x0


def write_parity(out, module, man, emb, prompts):
    import torch
    from safetensors.torch import save_file

    g = torch.Generator().manual_seed(1234)
    r, c, tokens, dim = man["resolution"], man["channels"], man["condition"]["tokens"], man["condition"]["dim"]
    tensors = {
        "module.sample": torch.randn(3, c, r, r, generator=g),
        "module.timestep": torch.tensor([0.0, 250.5, 999.0]),
        "module.text": torch.randn(3, tokens, dim, generator=g),
    }
    with torch.no_grad():
        tensors["module.out"] = module(tensors["module.sample"], tensors["module.timestep"],
                                       tensors["module.text"])
    cases = []
    named = [p for p in prompts if p]
    for i, (res, ab, guidance) in enumerate([(96, 0.9, 1.0), (96, 0.3, 7.5), (32, 0.05, 3.0), (48, 0.6, 0.0)]):
        x_t = torch.randn(2, 1, res, res, generator=g)
        prompt = named[i % len(named)] if named else ""
        tensors[f"case{i}.x_t"] = x_t
        tensors[f"case{i}.x0"] = reference_prediction(module, man, emb, x_t, ab, prompt, guidance)
        cases.append({"name": f"case{i}", "alpha_bar": ab, "prompt": prompt, "guidance_scale": guidance})
    save_file({k: v.contiguous() for k, v in tensors.items()}, str(out / "parity.safetensors"))
    (out / "parity.json").write_text(json.dumps({"cases": cases}, indent=1) + "\n")


# --- real models ----------------------------------------------------------------------------

def load_text_encoder(model):
    from transformers import T5EncoderModel, T5Tokenizer

    tok = T5Tokenizer.from_pretrained(model, subfolder="tokenizer")
    enc = T5EncoderModel.from_pretrained(model, subfolder="text_encoder").eval()
    return tok, enc


def encode(tok, enc, prompts, template, tokens):
    """T5 embeddings as DeepFloyd IF's pipeline makes them (77 tokens, attention-masked)."""
    import torch

    out = {}
    for p in prompts:
        text = template.format(p) if p else ""
        ids = tok(text, padding="max_length", max_length=tokens, truncation=True, add_special_tokens=True,
                  return_tensors="pt")
        with torch.no_grad():
            e = enc(ids.input_ids, attention_mask=ids.attention_mask)[0][0]
        out[p] = e.float()
    return out


def cmd_diffusers(args):
    import torch
    from diffusers import DDPMScheduler, UNet2DConditionModel

    model = args.model
    say(f"loading {model} (unet, scheduler)")
    try:
        unet = UNet2DConditionModel.from_pretrained(model, subfolder="unet", torch_dtype=torch.float32).eval()
        sched = DDPMScheduler.from_pretrained(model, subfolder="scheduler")
    except Exception as e:  # noqa: BLE001 - any loading failure is reported as such
        fail(f"could not load {model}: {e}\n(DeepFloyd IF needs its weights: accept the licence on its model page "
             "and log in with `huggingface-cli login`, or pass a local folder)")
    cfg = unet.config
    r = int(cfg.sample_size)
    c = int(cfg.in_channels)
    co = int(cfg.out_channels)
    pred = sched.config.prediction_type
    tokens = args.tokens
    prompts = sorted(set(args.prompt) | {""})
    say("loading the text encoder")
    tok, enc = load_text_encoder(model)
    emb = encode(tok, enc, prompts, args.template, tokens)
    dim = next(iter(emb.values())).shape[-1]
    module = make_wrapper(unet, r, c, co, tokens, dim)
    man = manifest(model.rstrip("/").split("/")[-1], model, r, c, co, pred, sched.alphas_cumprod.tolist(), tokens,
                   dim, args.template, ink=args.ink, clip_sample=bool(sched.config.clip_sample))
    write_prior(Path(args.out), module, man, emb)


def cmd_embed(args):
    import torch
    from safetensors.torch import load_file

    out = Path(args.dir)
    try:
        man = json.loads((out / "manifest.json").read_text())
    except (OSError, ValueError) as e:
        fail(f"{out} is not an exported prior ({e})")
    cond = man["condition"]
    emb = load_file(str(out / cond["file"]))
    have = {p: emb[k] for p, k in cond["prompts"].items()}
    new = [p for p in args.prompt if p not in have]
    if not new:
        say("every prompt already has an embedding")
        return
    src = man.get("source", "")
    if src.startswith("tiny:"):
        for p in new:
            have[p] = tiny_embedding(p, cond["tokens"], cond["dim"])
    else:
        tok, enc = load_text_encoder(src)
        have.update(encode(tok, enc, new, cond.get("template", "{}"), cond["tokens"]))
    module = torch.jit.load(str(out / man["module"]))
    write_prior(out, module, man, have)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("tiny", help="a tiny random UNet from a config alone (no download)")
    t.add_argument("out")
    t.add_argument("--prompt", action="append", default=[])
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--if-changed", action="store_true",
                   help="do nothing when OUT holds this script's export with these arguments")
    d = sub.add_parser("diffusers", help="a diffusers UNet (default: DeepFloyd IF stage I)")
    d.add_argument("model", nargs="?", default="DeepFloyd/IF-I-M-v1.0")
    d.add_argument("out")
    d.add_argument("--prompt", action="append", default=[])
    d.add_argument("--tokens", type=int, default=77)
    d.add_argument("--template", default="a black silhouette of a {} on a white background")
    d.add_argument("--ink", choices=["dark", "light"], default="dark")
    tp = sub.add_parser("tiny-pipeline", help="a tiny random diffusers pipeline folder (IF's layout)")
    tp.add_argument("out")
    tp.add_argument("--seed", type=int, default=0)
    e = sub.add_parser("embed", help="add prompts to an exported prior")
    e.add_argument("dir")
    e.add_argument("--prompt", action="append", required=True)
    sub.add_parser("setup", help="only create the virtual environment")
    args = ap.parse_args(argv)

    if args.cmd == "tiny" and args.if_changed and tiny_is_current(args):
        say(f"{args.out} is up to date")
        return
    extra = ()
    if args.cmd in ("diffusers", "tiny-pipeline", "setup") or (args.cmd == "embed" and not _is_tiny(args.dir)):
        # The T5 text encoder and its tokenizer.
        extra = (("transformers", "transformers"), ("sentencepiece", "sentencepiece"))
    if not in_venv():
        py = ensure_venv(extra)
        if args.cmd == "setup":
            say(f"ready: {VENV}")
            return
        os.execv(str(py), [str(py), os.path.abspath(__file__), *argv])
    {"tiny": cmd_tiny, "tiny-pipeline": cmd_tiny_pipeline, "diffusers": cmd_diffusers, "embed": cmd_embed,
     "setup": lambda a: None}[args.cmd](args)


def _is_tiny(d):
    try:
        return json.loads(Path(d, "manifest.json").read_text()).get("source", "").startswith("tiny:")
    except (OSError, ValueError):
        return True


if __name__ == "__main__":
    main(sys.argv[1:])
