# LACr's dynamic-layer gains k3 (angular speed error) and k4 (angular acceleration error) over a
# 5 x 5 grid on the paper's square, one lap each: the heat map shows where the defaults
# (k3 = 0.7, k4 = 0.3) sit and where the loop limit-cycles or diverges (k3/k4 = 0.9/0.9).
#   tracklab sweep --spec worlds/sweeps/lacr-gains.yaml --out runs/lacr-gains
config: ../paper-square.yaml
controllers: [lacr]
grid:
  controller.k3: "0.5:0.9:5"
  controller.k4: "0.1:0.9:5"
keep: failed
