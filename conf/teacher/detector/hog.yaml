# OpenCV's shipped HOG + linear SVM people detector: a real detector that needs no download.
_target_: radteach.camera.detect.HogDetector
