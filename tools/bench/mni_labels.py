#!/usr/bin/python3
# Three-material label volume of the MNI ICBM152 2009a template for the tet mesh benchmarks: CSF = 1, GM = 2,
# WM = 3, by the largest of (1 - GM - WM inside the T1 brain mask, GM, WM) probabilities; 0 outside or where
# the largest is below 0.25. Usage: mni_labels.py [DATA_DIR] OUT.nii.gz  (needs python3-nibabel)
import sys

import nibabel as nib
import numpy as np

args = sys.argv[1:]
d = args[0] if len(args) > 1 else "../shared/data/mni_icbm152_2009a"
out = args[-1]
t1 = nib.load(f"{d}/mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz")
gm = nib.load(f"{d}/mni_icbm152_gm_tal_nlin_sym_09a_converted.nii.gz").get_fdata()
wm = nib.load(f"{d}/mni_icbm152_wm_tal_nlin_sym_09a_converted.nii.gz").get_fdata()
t = t1.get_fdata()
csf = np.where(t > 0, 255 - np.minimum(gm + wm, 255), 0)
p = np.stack([csf, gm, wm])
mask = (t > 0) | (gm > 0) | (wm > 0)
lab = np.zeros(gm.shape, np.uint8)
lab[mask] = (np.argmax(p, 0) + 1)[mask]
lab[mask & (p.max(0) < 64)] = 0
img = nib.Nifti1Image(lab, t1.affine)
img.header.set_data_dtype(np.uint8)
nib.save(img, out)
print(out, "voxels per label", np.bincount(lab.ravel(), minlength=4).tolist())
