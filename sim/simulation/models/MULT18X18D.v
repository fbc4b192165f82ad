// A behavioural model of Lattice ECP5's MULT18X18D, for simulating the netlist that
// hdl/multiply.py elaborates for ECP5 (tests/test_verilator.py). It models the one
// configuration used there, from the ECP5 sysDSP usage guide (FPGA-TN-02205): A and B and
// their sign controls registered on CLK0, no pipeline register, the 36-bit product registered
// on CLK0, clock enable CE0, synchronous reset RST0. Any other configuration stops the
// simulation. Yosys ships only a black box of the primitive.
module MULT18X18D #(
  parameter REG_INPUTA_CLK = "NONE", parameter REG_INPUTB_CLK = "NONE",
  parameter REG_PIPELINE_CLK = "NONE", parameter REG_OUTPUT_CLK = "NONE",
  parameter CLK0_DIV = "ENABLED", parameter GSR = "ENABLED",
  parameter SOURCEB_MODE = "B_SHIFT", parameter RESETMODE = "SYNC"
) (
  input A17, A16, A15, A14, A13, A12, A11, A10, A9, A8, A7, A6, A5, A4, A3, A2, A1, A0,
  input B17, B16, B15, B14, B13, B12, B11, B10, B9, B8, B7, B6, B5, B4, B3, B2, B1, B0,
  input SIGNEDA, SIGNEDB, CLK0, CE0, RST0,
  output P35, P34, P33, P32, P31, P30, P29, P28, P27, P26, P25, P24, P23, P22, P21, P20, P19, P18,
         P17, P16, P15, P14, P13, P12, P11, P10, P9, P8, P7, P6, P5, P4, P3, P2, P1, P0
);
  initial begin
    if (REG_INPUTA_CLK != "CLK0" || REG_INPUTB_CLK != "CLK0" || REG_PIPELINE_CLK != "NONE"
        || REG_OUTPUT_CLK != "CLK0" || RESETMODE != "SYNC" || SOURCEB_MODE != "B_SHIFT")
      $fatal(1, "MULT18X18D model: only input and output registers on CLK0 are modelled");
  end
  reg [17:0] a, b;
  reg sa, sb;
  reg [35:0] p;
  // Each operand as 19-bit two's complement: sign-extended when signed, zero-extended when not.
  wire signed [18:0] wa = {sa & a[17], a};
  wire signed [18:0] wb = {sb & b[17], b};
  wire signed [37:0] product = wa * wb;
  always @(posedge CLK0) begin
    if (RST0) begin
      a <= 18'd0; b <= 18'd0; sa <= 1'b0; sb <= 1'b0; p <= 36'd0;
    end else if (CE0) begin
      a <= {A17, A16, A15, A14, A13, A12, A11, A10, A9, A8, A7, A6, A5, A4, A3, A2, A1, A0};
      b <= {B17, B16, B15, B14, B13, B12, B11, B10, B9, B8, B7, B6, B5, B4, B3, B2, B1, B0};
      sa <= SIGNEDA; sb <= SIGNEDB; p <= product[35:0];
    end
  end
  assign {P35, P34, P33, P32, P31, P30, P29, P28, P27, P26, P25, P24, P23, P22, P21, P20, P19, P18,
          P17, P16, P15, P14, P13, P12, P11, P10, P9, P8, P7, P6, P5, P4, P3, P2, P1, P0} = p;
endmodule
