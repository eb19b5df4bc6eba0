"""Deployment: ONNX export (needs torch) and the torch-free 50 Hz deploy loop on onnxruntime.
"""
