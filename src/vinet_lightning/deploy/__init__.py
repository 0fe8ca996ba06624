"""The robot bundle: export (TorchScript; torch.export and ONNX beside it), build, verify.

``python -m vinet_lightning.deploy --model vinet@champion`` builds it from the registry;
``… verify BUNDLE`` checks it on the target. The format (layout, manifest, integrity, signing) is
on the artifacts floor: :mod:`vinet_lightning.artifacts.bundle`.
"""
