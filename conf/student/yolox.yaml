# YOLOX, camera only (the baseline of rv_yolox): CSPDarknet + PAFPN + decoupled anchor-free head, strides 8/16/32.
# size: cpu (depth 0.33, width 0.125; two CPU cores), or YOLOX's nano, tiny, s, m, l, x; depth / width override it.
_target_: radteach.models.yolox.YOLOX
num_classes: 1               # the simulator's classes: person
size: cpu
depth: null
width: null
radar: false
