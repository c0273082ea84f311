2
H:\RTI\jpeg exports\IMG_0498.jpg 0.5 0.5 0.7071
H:\RTI\IMG_0499.jpg -1e-1 2E-1 9.7e-1
